// ARM semihosting (the "Semihosting for AArch32 and AArch64" spec, v2): a debugger or QEMU
// (-semihosting-config enable=on,target=native) services BKPT 0xAB with r0 = operation,
// r1 = parameter block. Used by the emulated board for console output and the exit status.
// On real hardware without a debugger attached BKPT escalates to HardFault: production images
// (nucleo-h743zi) never call these.
#pragma once

#include <cstddef>
#include <cstdint>

namespace bf::semihost {

// Writes len bytes to the host console (SYS_WRITE on the ":tt" handle).
void write(const char* s, std::size_t len);
// Writes a NUL-terminated string.
void puts(const char* s);
// Writes v as 0x%08x.
void put_hex(std::uint32_t v);
// Writes v in decimal.
void put_dec(std::uint64_t v);
// Ends the emulation with this exit status (SYS_EXIT_EXTENDED, ADP_Stopped_ApplicationExit).
[[noreturn]] void exit(int status);
// The host-side command line (SYS_GET_CMDLINE; QEMU: the image name, then -append's text),
// NUL-terminated in buf. Returns its length, or -1 when the host gives none.
int cmdline(char* buf, std::size_t size);
// Seconds since the epoch on the host (SYS_TIME) and centiseconds since start (SYS_CLOCK).
std::uint32_t time_s();
std::uint32_t clock_cs();

// Host files (SYS_OPEN/CLOSE/READ/WRITE/SEEK/FLEN), for the emulated board's flash store
// (boards/qemu-mps2-an500/semihost_file.hpp). mode is the spec's fopen index: 3 = "r+b",
// 7 = "w+b". open: a handle >= 0, or -1. read_file/write_file: bytes transferred.
int open_file(const char* path, std::uint32_t mode);
bool close_file(int handle);
std::uint32_t read_file(int handle, void* buf, std::uint32_t len);
std::uint32_t write_file(int handle, const void* buf, std::uint32_t len);
bool seek_file(int handle, std::uint32_t pos);
std::int32_t file_length(int handle);

}  // namespace bf::semihost
