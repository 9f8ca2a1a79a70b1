// newlib system calls for the on-target test image (CppUTest): console on semihosting, a heap
// between _heap_start and _heap_end (linker/mem_mps2_an500_test.ld), no files. Only the test
// image links this file; production images have no heap and no stdio.
#include <sys/stat.h>
#include <sys/time.h>
#include <sys/times.h>

#include <cerrno>
#include <cstddef>
#include <cstdint>

#include "boards/cortex-m/semihost.hpp"

#undef errno
extern "C" int errno;

extern "C" {
extern char _heap_start, _heap_end;

// The full libstdc++ registers its thread-local EH globals' destructor with __cxa_atexit, which
// names the image's DSO handle (normally from crtbegin.o, not linked with -nostartfiles).
void* __dso_handle = nullptr;

void* _sbrk(std::ptrdiff_t incr) {
  static char* brk = &_heap_start;
  if (incr > &_heap_end - brk || incr < &_heap_start - brk) {
    errno = ENOMEM;
    return reinterpret_cast<void*>(-1);
  }
  char* old = brk;
  brk += incr;
  return old;
}

int _write(int fd, const char* buf, int len) {
  if (fd != 1 && fd != 2) {
    errno = EBADF;
    return -1;
  }
  bf::semihost::write(buf, static_cast<std::size_t>(len));
  return len;
}

int _read(int, char*, int) { return 0; }
int _open(const char*, int, ...) {
  errno = ENOENT;  // CppUTest's JUnit output (-ojunit) would need files: not on target
  return -1;
}
int _close(int) { return -1; }
int _lseek(int, int, int) { return 0; }
int _isatty(int fd) { return fd <= 2 ? 1 : 0; }
int _fstat(int, struct stat* st) {
  st->st_mode = S_IFCHR;
  return 0;
}
int _getpid() { return 1; }
int _kill(int, int) {
  errno = EINVAL;
  return -1;
}
void _exit(int rc) { bf::semihost::exit(rc); }
int _gettimeofday(struct timeval* tv, void*) {
  if (tv != nullptr) {
    tv->tv_sec = static_cast<time_t>(bf::semihost::time_s());
    tv->tv_usec = 0;
  }
  return 0;
}
clock_t _times(struct tms* t) {
  const clock_t c = static_cast<clock_t>(bf::semihost::clock_cs());
  if (t != nullptr) *t = {c, 0, 0, 0};
  return c;
}
}
