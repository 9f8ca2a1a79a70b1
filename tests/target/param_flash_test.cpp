// The STM32H7 parameter-flash primitives (hal/stm32h7/flash.cpp) against plain memory for the
// flash controller's registers and for bank 2's two parameter sectors: which registers they
// program, where the 256-bit flash word lands, byte order, argument checks, error flags. The
// test plays the controller (clearing LOCK after the key sequence, raising error flags).
// Runs on host and target; erase/program timing and real flash behaviour are not modelled.
#include "hal/stm32h7/flash.hpp"

#include <array>
#include <cstdint>

#include "firmware/params/two_sector_store.hpp"
#include "hal/stm32h7/regs.hpp"

#include <CppUTest/TestHarness.h>

using namespace bf::stm32h7;

namespace {
alignas(32) std::array<std::uint32_t, 0x120 / 4> g_regs;
alignas(32) std::array<std::uint8_t, 2 * 128 * 1024> g_sectors;  // bank 2 sectors 6 and 7
std::uint32_t& R(std::uint32_t abs) { return g_regs[(abs - flash::kBase) / 4]; }

ParamFlash::Map fake_map() {
  ParamFlash::Map m;
  m.regs = reinterpret_cast<std::uintptr_t>(g_regs.data());
  // bank2 such that its sector 6 starts at g_sectors (never dereferenced below that).
  m.bank2 = reinterpret_cast<std::uintptr_t>(g_sectors.data()) - 6u * 128u * 1024u;
  m.dcache = false;
  return m;
}
}  // namespace

TEST_GROUP(ParamFlash) {
  ParamFlash f{fake_map()};
  void setup() override {
    g_regs.fill(0);
    g_sectors.fill(0xFF);
  }
};

TEST(ParamFlash, SatisfiesTheStoreConceptWithH7Geometry) {
  static_assert(bf::params::SectorFlash<ParamFlash>);
  LONGS_EQUAL(128 * 1024, f.sector_size());
  LONGS_EQUAL(32, f.program_unit());
}

TEST(ParamFlash, ProgramWritesOneFlashWordLittleEndianAndRelocks) {
  std::array<std::uint8_t, 32> w{};
  for (std::size_t i = 0; i < w.size(); ++i) w[i] = static_cast<std::uint8_t>(i + 1);
  CHECK(f.program(1, 64, w));
  for (std::size_t i = 0; i < 32; ++i) LONGS_EQUAL(i + 1, g_sectors[128 * 1024 + 64 + i]);
  LONGS_EQUAL(0xFF, g_sectors[128 * 1024 + 63]);
  LONGS_EQUAL(0xFF, g_sectors[128 * 1024 + 96]);
  // PG cleared again, PSIZE x64, locked at the end.
  LONGS_EQUAL(flash::CR_PSIZE_X64 | flash::CR_LOCK, R(flash::CR(2)));
  std::array<std::uint8_t, 32> back{};
  CHECK(f.read(1, 64, back));
  for (std::size_t i = 0; i < 32; ++i) LONGS_EQUAL(i + 1, back[i]);
}

TEST(ParamFlash, UnlockUsesTheKeySequenceAndFailsIfLockStays) {
  R(flash::CR(2)) = flash::CR_LOCK;  // the controller stays locked: wrong keys, or locked until reset
  std::array<std::uint8_t, 32> w{};
  CHECK(!f.program(0, 0, w));
  LONGS_EQUAL(flash::kKey2, R(flash::KEYR(2)));  // the last key written
  CHECK(!f.erase(0));
}

TEST(ParamFlash, EraseSelectsTheSectorOfBank2) {
  CHECK(f.erase(1));
  // SER and START are cleared after the operation; SNB stays as programmed.
  LONGS_EQUAL(flash::CR_PSIZE_X64 | flash::cr_snb(7) | flash::CR_LOCK, R(flash::CR(2)));
  LONGS_EQUAL(0, R(flash::KEYR(2)));  // was unlocked: no keys needed
  R(flash::CR(2)) = R(flash::CR(2)) & ~flash::CR_LOCK;  // the hardware's answer to the key sequence
  CHECK(f.erase(0));
  LONGS_EQUAL(flash::CR_PSIZE_X64 | flash::cr_snb(6) | flash::CR_LOCK, R(flash::CR(2)));
}

TEST(ParamFlash, ErrorFlagsFailTheOperationAndAreCleared) {
  R(flash::SR(2)) = 1u << 18;  // PGSERR
  std::array<std::uint8_t, 32> w{};
  R(flash::CR(2)) = 0;
  CHECK(!f.program(0, 0, w));
  CHECK((R(flash::CCR(2)) & (1u << 18)) != 0);
}

TEST(ParamFlash, ArgumentsOutsideTheSectorsOrUnalignedAreRefused) {
  std::array<std::uint8_t, 32> w{};
  std::array<std::uint8_t, 16> half{};
  CHECK(!f.program(2, 0, w));                 // only sectors 0 and 1
  CHECK(!f.program(0, 16, w));                // not on a flash-word boundary
  CHECK(!f.program(0, 0, half));              // not a whole flash word
  CHECK(!f.program(0, 128 * 1024, w));        // past the sector
  CHECK(!f.erase(2));
  std::array<std::uint8_t, 8> out{};
  CHECK(!f.read(0, 128 * 1024 - 4, out));     // crosses the end
  CHECK(f.read(1, 128 * 1024 - 8, out));
  LONGS_EQUAL(0, R(flash::KEYR(2)));          // nothing was attempted
}
