#include "hal/linux/file_param_store.hpp"

#include <stdlib.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <string>

#include <CppUTest/TestHarness.h>

using namespace bf::hal;

TEST_GROUP(FileParamStore) {
  std::string dir;
  std::array<std::uint8_t, 16> out{};
  void setup() override {
    char tmpl[] = "/tmp/bf_params_XXXXXX";
    CHECK(mkdtemp(tmpl) != nullptr);
    dir = tmpl;
  }
  void teardown() override {
    std::remove((dir + "/p.bin").c_str());
    std::remove((dir + "/p.bin.tmp").c_str());
    rmdir(dir.c_str());
  }
};

TEST(FileParamStore, MissingFileIsEmpty) {
  FileParamStore s(dir + "/p.bin");
  LONGS_EQUAL(0, s.load(out));
}

TEST(FileParamStore, SaveThenLoadAndReplace) {
  FileParamStore s(dir + "/p.bin");
  const std::array<std::uint8_t, 5> r1{1, 2, 3, 4, 5};
  const std::array<std::uint8_t, 3> r2{7, 8, 9};
  CHECK(s.save(r1) == IoResult::Ok);
  LONGS_EQUAL(5, s.load(out));
  MEMCMP_EQUAL(r1.data(), out.data(), 5);
  CHECK(s.save(r2) == IoResult::Ok);
  LONGS_EQUAL(3, s.load(out));
  MEMCMP_EQUAL(r2.data(), out.data(), 3);
  CHECK(access((dir + "/p.bin.tmp").c_str(), F_OK) != 0);  // no temp file left behind
}

TEST(FileParamStore, InterruptedSaveLeavesOldRecord) {
  // A power cut before the rename leaves PATH.tmp with part of the new record: load ignores it
  FileParamStore s(dir + "/p.bin");
  const std::array<std::uint8_t, 2> r1{0xAA, 0xBB};
  CHECK(s.save(r1) == IoResult::Ok);
  FILE* f = std::fopen((dir + "/p.bin.tmp").c_str(), "w");
  std::fputs("half", f);
  std::fclose(f);
  LONGS_EQUAL(2, s.load(out));
  UNSIGNED_LONGS_EQUAL(0xAA, out[0]);
  CHECK(s.save(r1) == IoResult::Ok);  // the stale temp file is overwritten
}

TEST(FileParamStore, TooLargeRecordIsUnreadable) {
  FileParamStore s(dir + "/p.bin");
  std::array<std::uint8_t, 32> big{};
  (void)s.save(big);  // written whole; what the test asks is that a too-large record never loads
  LONGS_EQUAL(-1, s.load(out));
}

TEST(FileParamStore, UnwritableDirectoryFailsWithReason) {
  FileParamStore s("/nonexistent-dir/p.bin");
  const std::array<std::uint8_t, 1> r{1};
  CHECK(s.save(r) == IoResult::Error);
  CHECK(s.error().find("/nonexistent-dir/p.bin.tmp") != std::string::npos);
}
