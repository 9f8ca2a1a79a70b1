#include "boards/qemu-mps2-an500/lan9118.hpp"

namespace bf::mps2 {
namespace {

constexpr std::uint32_t RX_DATA_FIFO = 0x00, TX_DATA_FIFO = 0x20, RX_STATUS_FIFO = 0x40, ID_REV = 0x50,
                        BYTE_TEST = 0x64, TX_CFG = 0x70, HW_CFG = 0x74, RX_FIFO_INF = 0x7C, TX_FIFO_INF = 0x80,
                        PMT_CTRL = 0x84, MAC_CSR_CMD = 0xA4, MAC_CSR_DATA = 0xA8;
constexpr std::uint32_t MAC_CR = 1, ADDRH = 2, ADDRL = 3;
constexpr std::uint32_t MAC_CR_RXEN = 1u << 2, MAC_CR_TXEN = 1u << 3, MAC_CR_FDPX = 1u << 20;
constexpr std::uint32_t CSR_BUSY = 1u << 31, CSR_READ = 1u << 30;

volatile std::uint32_t& r(std::uint32_t off) { return *reinterpret_cast<volatile std::uint32_t*>(Lan9118::kBase + off); }

bool csr_wait() {
  for (int i = 0; i < 100000; ++i)
    if ((r(MAC_CSR_CMD) & CSR_BUSY) == 0) return true;
  return false;
}
// MAC CSR access through the bounded busy wait: false when the controller never finished (init fails).
bool mac_read(std::uint32_t reg, std::uint32_t& v) {
  if (!csr_wait()) return false;
  r(MAC_CSR_CMD) = CSR_BUSY | CSR_READ | reg;
  if (!csr_wait()) return false;
  v = r(MAC_CSR_DATA);
  return true;
}
bool mac_write(std::uint32_t reg, std::uint32_t v) {
  if (!csr_wait()) return false;
  r(MAC_CSR_DATA) = v;
  r(MAC_CSR_CMD) = CSR_BUSY | reg;
  return csr_wait();
}

}  // namespace

bool Lan9118::init(std::array<std::uint8_t, 6>& mac) {
  if (r(BYTE_TEST) != 0x87654321u) return false;  // §5.3.6: fixed pattern, also proves byte order
  if ((r(ID_REV) >> 16) != 0x0118u) return false;
  r(HW_CFG) = 1u;  // SRST
  for (int i = 0; (r(HW_CFG) & 1u) != 0; ++i)
    if (i > 100000) return false;
  for (int i = 0; (r(PMT_CTRL) & 1u) == 0; ++i)  // READY
    if (i > 100000) return false;
  bool zero = true;
  for (auto b : mac) zero = zero && b == 0;
  if (zero) {
    std::uint32_t lo = 0, hi = 0;
    if (!mac_read(ADDRL, lo) || !mac_read(ADDRH, hi)) return false;
    mac = {static_cast<std::uint8_t>(lo), static_cast<std::uint8_t>(lo >> 8), static_cast<std::uint8_t>(lo >> 16),
           static_cast<std::uint8_t>(lo >> 24), static_cast<std::uint8_t>(hi), static_cast<std::uint8_t>(hi >> 8)};
  } else {
    if (!mac_write(ADDRL, std::uint32_t{mac[0]} | std::uint32_t{mac[1]} << 8 | std::uint32_t{mac[2]} << 16 |
                              std::uint32_t{mac[3]} << 24) ||
        !mac_write(ADDRH, std::uint32_t{mac[4]} | std::uint32_t{mac[5]} << 8))
      return false;
  }
  if (!mac_write(MAC_CR, MAC_CR_RXEN | MAC_CR_TXEN | MAC_CR_FDPX)) return false;
  r(TX_CFG) = 1u << 1;  // TX_ON
  return true;
}

std::int32_t Lan9118::receive(std::span<std::uint8_t> buf) {
  if (((r(RX_FIFO_INF) >> 16) & 0xFFu) == 0) return 0;  // RXSUSED: no status word waiting
  const std::uint32_t status = r(RX_STATUS_FIFO);
  const std::uint32_t len = (status >> 16) & 0x3FFFu;  // includes the 4-byte FCS
  const std::uint32_t words = (len + 3) / 4;
  const bool bad = (status & (1u << 15)) != 0 || len < 4;
  const bool fits = len - 4 <= buf.size();
  for (std::uint32_t w = 0; w < words; ++w) {
    const std::uint32_t v = r(RX_DATA_FIFO);  // always drain the whole frame
    if (bad || !fits) continue;
    for (std::uint32_t k = 0; k < 4; ++k) {
      const std::uint32_t i = 4 * w + k;
      if (i < len - 4) buf[i] = static_cast<std::uint8_t>(v >> (8 * k));
    }
  }
  if (bad) {
    ++rx_errors;
    return -1;
  }
  if (!fits) {
    ++rx_too_big;
    return -1;
  }
  return static_cast<std::int32_t>(len - 4);
}

hal::IoResult Lan9118::send(std::span<const std::uint8_t> frame) {
  const auto len = static_cast<std::uint32_t>(frame.size());
  if (len == 0 || len > 1514) return hal::IoResult::Error;
  if ((r(TX_FIFO_INF) & 0xFFFFu) < len + 8) return hal::IoResult::WouldBlock;  // TDFREE bytes
  // TX command A: first + last segment, buffer size; command B: packet tag (= length) and length.
  r(TX_DATA_FIFO) = (1u << 13) | (1u << 12) | len;
  r(TX_DATA_FIFO) = (len << 16) | len;
  for (std::uint32_t i = 0; i < len; i += 4) {
    std::uint32_t v = 0;
    for (std::uint32_t k = 0; k < 4 && i + k < len; ++k) v |= std::uint32_t{frame[i + k]} << (8 * k);
    r(TX_DATA_FIFO) = v;
  }
  return hal::IoResult::Ok;
}

}  // namespace bf::mps2
