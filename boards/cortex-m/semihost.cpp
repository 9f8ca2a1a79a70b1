#include "boards/cortex-m/semihost.hpp"

namespace bf::semihost {
namespace {

// Operation numbers from the semihosting specification.
constexpr std::uint32_t kSysOpen = 0x01, kSysClose = 0x02, kSysWrite = 0x05, kSysRead = 0x06, kSysSeek = 0x0A,
                        kSysFlen = 0x0C, kSysClock = 0x10, kSysTime = 0x11, kSysGetCmdline = 0x15,
                        kSysExitExtended = 0x20;
constexpr std::uint32_t kAdpStoppedApplicationExit = 0x20026;

std::uint32_t call(std::uint32_t op, const void* arg) {
  register std::uint32_t r0 asm("r0") = op;
  register const void* r1 asm("r1") = arg;
  asm volatile("bkpt 0xAB" : "+r"(r0) : "r"(r1) : "memory");
  return r0;
}

std::int32_t g_tt = -1;  // host console handle, opened on first use

std::int32_t console() {
  if (g_tt < 0) {
    static const char kTt[] = ":tt";
    const std::uint32_t args[3] = {reinterpret_cast<std::uint32_t>(kTt), 4 /* "w" */, 3};
    g_tt = static_cast<std::int32_t>(call(kSysOpen, args));
  }
  return g_tt;
}

}  // namespace

void write(const char* s, std::size_t len) {
  if (len == 0) return;
  const std::uint32_t args[3] = {static_cast<std::uint32_t>(console()), reinterpret_cast<std::uint32_t>(s),
                                 static_cast<std::uint32_t>(len)};
  (void)call(kSysWrite, args);
}

void puts(const char* s) {
  std::size_t n = 0;
  while (s[n] != '\0') ++n;
  write(s, n);
}

void put_hex(std::uint32_t v) {
  char b[10] = {'0', 'x'};
  for (int i = 0; i < 8; ++i) b[2 + i] = "0123456789abcdef"[(v >> (28 - 4 * i)) & 0xFu];
  write(b, sizeof b);
}

void put_dec(std::uint64_t v) {
  char b[20];
  std::size_t n = 0;
  do {
    b[sizeof b - 1 - n++] = static_cast<char>('0' + v % 10);
    v /= 10;
  } while (v != 0 && n < sizeof b);
  write(b + sizeof b - n, n);
}

void exit(int status) {
  const std::uint32_t args[2] = {kAdpStoppedApplicationExit, static_cast<std::uint32_t>(status)};
  for (;;) (void)call(kSysExitExtended, args);
}

int cmdline(char* buf, std::size_t size) {
  if (size == 0) return -1;
  std::uint32_t args[2] = {reinterpret_cast<std::uint32_t>(buf), static_cast<std::uint32_t>(size)};
  if (call(kSysGetCmdline, args) != 0) return -1;
  const std::size_t n = args[1] < size ? args[1] : size - 1;
  buf[n] = '\0';
  return static_cast<int>(n);
}

int open_file(const char* path, std::uint32_t mode) {
  std::uint32_t n = 0;
  while (path[n] != '\0') ++n;
  const std::uint32_t args[3] = {reinterpret_cast<std::uint32_t>(path), mode, n};
  return static_cast<int>(static_cast<std::int32_t>(call(kSysOpen, args)));
}

bool close_file(int handle) {
  const std::uint32_t args[1] = {static_cast<std::uint32_t>(handle)};
  return call(kSysClose, args) == 0;
}

// SYS_READ and SYS_WRITE return the number of bytes NOT transferred.
std::uint32_t read_file(int handle, void* buf, std::uint32_t len) {
  const std::uint32_t args[3] = {static_cast<std::uint32_t>(handle), reinterpret_cast<std::uint32_t>(buf), len};
  const std::uint32_t left = call(kSysRead, args);
  return left > len ? 0 : len - left;
}

std::uint32_t write_file(int handle, const void* buf, std::uint32_t len) {
  const std::uint32_t args[3] = {static_cast<std::uint32_t>(handle), reinterpret_cast<std::uint32_t>(buf), len};
  const std::uint32_t left = call(kSysWrite, args);
  return left > len ? 0 : len - left;
}

bool seek_file(int handle, std::uint32_t pos) {
  const std::uint32_t args[2] = {static_cast<std::uint32_t>(handle), pos};
  return call(kSysSeek, args) == 0;
}

std::int32_t file_length(int handle) {
  const std::uint32_t args[1] = {static_cast<std::uint32_t>(handle)};
  return static_cast<std::int32_t>(call(kSysFlen, args));
}

std::uint32_t time_s() { return call(kSysTime, nullptr); }
std::uint32_t clock_cs() { return call(kSysClock, nullptr); }

}  // namespace bf::semihost
