// rtnetlink query on interfaces every host has (lo); the vcan suite checks vcan0.
#include "hal/linux/can_netlink.hpp"

#include <CppUTest/TestHarness.h>

using namespace bf::hal;

TEST_GROUP(CanNetlink) {
  CanLinkInfo info;
  std::string err;
};

TEST(CanNetlink, LoopbackHasNoController) {
  CHECK_TEXT(query_can_link("lo", info, err), err.c_str());
  CHECK(info.found);
  CHECK_FALSE(info.has_controller);
  UNSIGNED_LONGS_EQUAL(0, info.bitrate);
}

TEST(CanNetlink, MissingInterfaceIsAnError) {
  CHECK_FALSE(query_can_link("bfnocan7", info, err));
  CHECK_FALSE(info.found);
  CHECK(err.find("bfnocan7") != std::string::npos);
}
