#include "hal/virtual/virtual_param_store.hpp"

#include <array>

#include "firmware/params/param_record.hpp"

#include <CppUTest/TestHarness.h>

using namespace bf::hal;

// The largest parameter record (every stored value of the table) must fit the virtual store, or a
// table that grew would make every save fail on the virtual HAL.
static_assert(bf::params::kMaxRecord <= VirtualParamStore::kCapacity);

TEST_GROUP(VirtualParamStore) {
  VirtualParamStore store;
  std::array<std::uint8_t, 8> out{};
  const std::array<std::uint8_t, 4> old_rec{1, 2, 3, 4};
  const std::array<std::uint8_t, 4> new_rec{9, 8, 7, 6};
};

TEST(VirtualParamStore, EmptyThenRoundTrip) {
  LONGS_EQUAL(0, store.load(out));
  CHECK(store.save(old_rec) == IoResult::Ok);
  LONGS_EQUAL(4, store.load(out));
  MEMCMP_EQUAL(old_rec.data(), out.data(), 4);
  std::array<std::uint8_t, 3> small{};
  LONGS_EQUAL(-1, store.load(small));
}

TEST(VirtualParamStore, FailedSaveKeepsOld) {
  (void)store.save(old_rec);
  store.fail_next_saves(1);
  CHECK(store.save(new_rec) == IoResult::Error);
  LONGS_EQUAL(4, store.load(out));
  MEMCMP_EQUAL(old_rec.data(), out.data(), 4);
  CHECK(store.save(new_rec) == IoResult::Ok);
  UNSIGNED_LONGS_EQUAL(1, store.saves_failed());
}

TEST(VirtualParamStore, PowerCutAtomicKeepsOld) {
  (void)store.save(old_rec);
  store.cut_power_in_next_save(2);
  CHECK(store.save(new_rec) == IoResult::Error);
  store.load(out);
  MEMCMP_EQUAL(old_rec.data(), out.data(), 4);
}

TEST(VirtualParamStore, PowerCutTornLeavesPrefixAndErasedBytes) {
  store.set_torn_writes(true);
  (void)store.save(old_rec);
  store.cut_power_in_next_save(2);
  CHECK(store.save(new_rec) == IoResult::Error);
  LONGS_EQUAL(4, store.load(out));
  const std::array<std::uint8_t, 4> torn{9, 8, 0xFF, 0xFF};
  MEMCMP_EQUAL(torn.data(), out.data(), 4);
}

TEST(VirtualParamStore, CorruptAndUnreadable) {
  (void)store.save(old_rec);
  CHECK(store.corrupt(3, 0x80));
  CHECK_FALSE(store.corrupt(4, 0x80));
  store.load(out);
  UNSIGNED_LONGS_EQUAL(0x84, out[3]);
  store.set_unreadable(true);
  LONGS_EQUAL(-1, store.load(out));
}
