// Host side of the parameter service: text conversion (exact decimals), the generated EDS read
// back as CiA 306 INI and checked against the table, the SDO client against the firmware node
// running in-process, persistence through the file store, and the `beltforce param` CLI
// printing aborts as their meaning.
#include <array>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <sstream>
#include <string>

#include "firmware/params/param_table.hpp"
#include "host-tools/lib/params/param_export.hpp"
#include "host-tools/lib/params/param_text.hpp"
#include "host-tools/lib/params/sdo_client.hpp"
#include "host-tools/lib/params/sim_device.hpp"
#include "tests/host/run_command.hpp"
#include "tests/host/scratch_dir.hpp"

#include <CppUTest/TestHarness.h>

using namespace bf;
using namespace bf::params;
using namespace bf::params::host;

namespace {

// The entry list is built once, on first use, and kept: build it before the tests so CppUTest's
// per-test leak check does not count it.
const bool g_entries_built = !entries().empty();

using Ini = std::map<std::string, std::map<std::string, std::string>>;

Ini parse_ini(const std::string& text) {
  Ini ini;
  std::istringstream in(text);
  std::string line, section;
  while (std::getline(in, line)) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty() || line[0] == ';') continue;
    if (line[0] == '[') {
      section = line.substr(1, line.find(']') - 1);
      ini[section];
      continue;
    }
    const auto eq = line.find('=');
    if (eq != std::string::npos) ini[section][line.substr(0, eq)] = line.substr(eq + 1);
  }
  return ini;
}

std::string hex4(unsigned v) {
  char b[8];
  std::snprintf(b, sizeof b, "%04X", v);
  return b;
}

std::string run_cmd(const std::string& cmd, int* status) {
  auto r = bf::testing::run_command(cmd);
  *status = r.status;
  return r.output;
}

std::int64_t read_int(SdoClient& c, const Entry& e) {
  const auto b = c.upload(e.index, e.sub);
  std::uint32_t u = 0;
  for (std::size_t k = b.size(); k-- > 0;) u = (u << 8) | b[k];
  return entry_type(e) == PType::Q16 ? static_cast<std::int32_t>(u) : static_cast<std::int64_t>(u);
}
void write_int(SdoClient& c, const Entry& e, std::int64_t v) {
  std::vector<std::uint8_t> b(wire_size(e));
  for (std::size_t k = 0; k < b.size(); ++k) b[k] = static_cast<std::uint8_t>(static_cast<std::uint64_t>(v) >> (8 * k));
  c.download(e.index, e.sub, b);
}

}  // namespace

TEST_GROUP(ParamText) {};

TEST(ParamText, DecimalsAreExactAndShortest) {
  STRCMP_EQUAL("0.1", q16_text(fx::q16::ratio(1, 10).raw()).c_str());
  STRCMP_EQUAL("-0.27", q16_text(fx::q16::ratio(-27, 100).raw()).c_str());
  STRCMP_EQUAL("15", q16_text(fx::q16::from_int(15).raw()).c_str());
  STRCMP_EQUAL("0.00002", q16_text(1).c_str());  // 1/65536 = 1.53e-5: 0.00002 is the shortest that maps back
  // Every raw value in a sweep round-trips through text.
  const Entry& kp = resolve("control.kp0");
  for (std::int64_t raw = -2000000; raw <= 2000000; raw += 7919)
    LONGS_EQUAL(raw, parse_value(kp, q16_text(static_cast<std::int32_t>(raw))));
  LONGS_EQUAL(fx::q16::ratio(35, 100).raw(), parse_value(kp, "0.35"));
  LONGS_EQUAL(fx::q16::ratio(-5, 1).raw(), parse_value(kp, "-5"));
  CHECK_THROWS(std::invalid_argument, parse_value(kp, "0.3.5"));
  CHECK_THROWS(std::invalid_argument, parse_value(kp, "abc"));
  CHECK_THROWS(std::invalid_argument, parse_value(kp, "40000"));
  const Entry& rule = resolve("fc1.dkp.rules[3]");
  LONGS_EQUAL(6, parse_value(rule, "PB"));
  STRCMP_EQUAL("NS", format_value(rule, 2).c_str());
  CHECK_THROWS(std::invalid_argument, parse_value(resolve("cell.cycle_us"), "4000.5"));
}

// Found by fuzz_param_value (tests/fuzz; the first input: "500" for a rule term): values the entry's wire type cannot carry were taken and
// then cut to the wire size (node ID 273 went out as 17, a valid ID), a Q15.16 decimal beyond the
// range saturated silently unless it was a whole number, 19+ decimals overflowed the denominator
// (signed overflow), and "0x" alone or with blanks, a sign or a NUL read as a number.
TEST(ParamText, ValuesTheWireTypeCannotCarryAreRefused) {
  CHECK_THROWS(std::invalid_argument, parse_value(resolve("canopen.node_id"), "273"));
  CHECK_THROWS(std::invalid_argument, parse_value(resolve("canopen.node_id"), "-1"));
  CHECK_THROWS(std::invalid_argument, parse_value(resolve("canopen.node_id"), "0x111"));
  CHECK_THROWS(std::invalid_argument, parse_value(resolve("fc1.dkp.rules[39]"), "500"));
  CHECK_THROWS(std::invalid_argument, parse_value(resolve("cell.cycle_us"), "0x1FFFFFFFF"));
  const Entry& kp = resolve("control.kp0");
  CHECK_THROWS(std::invalid_argument, parse_value(kp, "40000.5"));
  CHECK_THROWS(std::invalid_argument, parse_value(kp, "-32768.5"));
  CHECK_THROWS(std::invalid_argument, parse_value(kp, "0.0000000000000000000001"));
  CHECK_THROWS(std::invalid_argument, parse_value(kp, "0x"));
  CHECK_THROWS(std::invalid_argument, parse_value(kp, "0x 5"));
  CHECK_THROWS(std::invalid_argument, parse_value(kp, "0x-1"));
  CHECK_THROWS(std::invalid_argument, parse_value(resolve("canopen.node_id"), std::string("0x12\0zz", 7)));
  // the edges still go through
  LONGS_EQUAL(127, parse_value(resolve("canopen.node_id"), "127"));
  LONGS_EQUAL(0x7F, parse_value(resolve("canopen.node_id"), "0x7F"));
  LONGS_EQUAL(INT32_MAX, parse_value(kp, "32767.99998"));
  LONGS_EQUAL(INT32_MIN, parse_value(kp, "-32768"));
  LONGS_EQUAL(-1, parse_value(kp, "0xFFFFFFFF"));
  LONGS_EQUAL(fx::q16::ratio(1, 10).raw(), parse_value(kp, "0.1000000000"));
}

// Found by fuzz_param_value: the Q15.16 maximum printed as "32768" (the shortest decimal that
// saturates to it), which `param set` then refused as outside Q15.16: it did not round-trip.
TEST(ParamText, TheLimitsPrintAsValuesThatParseBack) {
  const Entry& kp = resolve("control.kp0");
  STRCMP_EQUAL("32767.99998", q16_text(INT32_MAX).c_str());
  STRCMP_EQUAL("-32768", q16_text(INT32_MIN).c_str());
  LONGS_EQUAL(INT32_MAX, parse_value(kp, q16_text(INT32_MAX)));
  LONGS_EQUAL(INT32_MAX - 1, parse_value(kp, q16_text(INT32_MAX - 1)));
  LONGS_EQUAL(INT32_MIN, parse_value(kp, q16_text(INT32_MIN)));
}

TEST(ParamText, NamesAndAddresses) {
  const Entry& a = resolve("fc1.e.points[2]");
  LONGS_EQUAL(0x2110, a.index);
  LONGS_EQUAL(3, a.sub);
  POINTERS_EQUAL(&a, &resolve("0x2110:03"));
  POINTERS_EQUAL(&a, &resolve("2110:3"));
  POINTERS_EQUAL(&a, &resolve("2110sub3"));
  const Entry& c = resolve("fc1.e.points.count");
  LONGS_EQUAL(0, c.sub);
  POINTERS_EQUAL(nullptr, c.row);
  CHECK_THROWS(std::invalid_argument, resolve("control.kp9"));
  CHECK_THROWS(std::invalid_argument, resolve("0x2110:09"));
  LONGS_EQUAL(7, entries_with_prefix("fc1.e.points").size());
}

TEST_GROUP(ParamEds) {};

// The EDS parsed back: every table entry has its section with the table's type, access and
// default; ARRAY/RECORD objects have SubNumber = entries incl. sub 0; object lists complete.
TEST(ParamEds, DescribesEveryEntry) {
  const Ini ini = parse_ini(export_eds());
  CHECK(ini.count("FileInfo") && ini.count("DeviceInfo"));
  STRCMP_EQUAL("4.0", ini.at("FileInfo").at("EDSVersion").c_str());
  std::size_t listed = 0;
  for (const char* sec : {"MandatoryObjects", "OptionalObjects", "ManufacturerObjects"})
    listed += static_cast<std::size_t>(std::stoul(ini.at(sec).at("SupportedObjects")));
  std::size_t objects = 0;
  std::uint16_t prev = 0;
  for (const auto& r : kParamTable) {
    if (objects == 0 || r.index != prev) ++objects;
    prev = r.index;
  }
  LONGS_EQUAL(objects, listed);
  for (const auto& e : entries()) {
    const bool var = e.row != nullptr && e.row->sub == 0 && e.row->count == 0 && !implicit_sub0(e.index) &&
                     highest_sub(e.index) == 0;
    char sub[8];
    std::snprintf(sub, sizeof sub, "sub%X", e.sub);
    const std::string sec = hex4(e.index) + (var ? "" : sub);
    CHECK_TEXT(ini.count(sec) == 1, sec.c_str());
    const auto& s = ini.at(sec);
    STRCMP_EQUAL("0x7", s.at("ObjectType").c_str());
    if (e.row == nullptr) {
      STRCMP_EQUAL("0x0005", s.at("DataType").c_str());
      LONGS_EQUAL(highest_sub(e.index), std::stol(s.at("DefaultValue")));
      continue;
    }
    char dt[8];
    std::snprintf(dt, sizeof dt, "0x%04X", cia_type_code(e.row->type));
    STRCMP_EQUAL(dt, s.at("DataType").c_str());
    STRCMP_EQUAL(std::string(access_name(e.row->access)).c_str(), s.at("AccessType").c_str());
    // CiA 306 (as lely-core's dcfchk checks it): a numeric default lies within its limits, for
    // every entry (issue 16: 0x2011..0x2014 had default 0 and LowLimit 1).
    if (e.row->type != PType::Str && e.row->type != PType::Bool && s.count("LowLimit") != 0 &&
        s.at("DefaultValue").find('$') == std::string::npos) {
      const long long d = std::stoll(s.at("DefaultValue"), nullptr, 0);
      const bool u32 = e.row->type == PType::U32 || e.row->unit == "bits";
      const long long lo = u32 ? static_cast<long long>(std::stoull(s.at("LowLimit"), nullptr, 0)) : std::stoll(s.at("LowLimit"), nullptr, 0);
      const long long hi = u32 ? static_cast<long long>(std::stoull(s.at("HighLimit"), nullptr, 0)) : std::stoll(s.at("HighLimit"), nullptr, 0);
      CHECK_TEXT(d >= lo && d <= hi, (sec + ": DefaultValue " + s.at("DefaultValue") + " outside " + s.at("LowLimit") + ".." +
                                      s.at("HighLimit")).c_str());
    }
    if (e.row->source == Source::Config && e.row->type == PType::Str) {
      STRCMP_EQUAL("ImFree", s.at("DefaultValue").c_str());
    } else if (e.row->source == Source::Config) {
      const std::int64_t d = std::stoll(s.at("DefaultValue"), nullptr, 0);
      LONGS_EQUAL(default_value(e, 0x10), d);
      if (e.row->type != PType::Bool) {
        CHECK(d >= std::stoll(s.at("LowLimit"), nullptr, 0));
        CHECK(d <= std::stoll(s.at("HighLimit"), nullptr, 0));
      }
    }
    if (!var) {
      const auto& obj = ini.at(hex4(e.index));
      const std::string type = obj.at("ObjectType");
      CHECK(type == "0x8" || type == "0x9");
      LONGS_EQUAL(highest_sub(e.index) + 1u - (e.index == 0x1800 || e.index == 0x1801 ? 2u : 0u),
                  std::stoul(obj.at("SubNumber")));  // TPDO comm. params skip sub 3 and 4
    }
  }
  STRCMP_EQUAL("0x8", ini.at("1003").at("ObjectType").c_str());
  STRCMP_EQUAL("8", ini.at("1003sub0").at("HighLimit").c_str());  // the device reports 0..8 entries
  STRCMP_EQUAL("0x9", ini.at("1018").at("ObjectType").c_str());
  STRCMP_EQUAL("$NODEID+0x40000180", ini.at("1800sub1").at("DefaultValue").c_str());
}

TEST_GROUP(ParamSim) {};

TEST(ParamSim, ClientAgainstFirmwareNode) {
  SimDevice dev;
  SdoClient c(dev, 0x10, 500);
  LONGS_EQUAL(control::default_fuzzy_pid_config().base.ki.raw(), read_int(c, resolve("control.ki0")));
  const auto name = c.upload(0x1008, 0);  // segmented
  STRCMP_EQUAL("beltforce", std::string(name.begin(), name.end()).c_str());
  write_int(c, resolve("cell.f_ref_n"), fx::q16::lit(12.0).raw());
  LONGS_EQUAL(fx::q16::lit(12.0).raw(), dev.node().params().cell.f_ref_n.raw());
  // A refusal arrives as SdoError with the code.
  try {
    write_int(c, resolve("control.delta_off_n"), fx::q16::lit(7.0).raw());
    FAIL("write should have been refused");
  } catch (const SdoError& e) {
    UNSIGNED_LONGS_EQUAL(0x06040043, static_cast<std::uint32_t>(e.code()));
    CHECK(std::string(e.what()).find("parameter incompatibility") != std::string::npos);
  }
  // Wrong node: the client times out and says so.
  SdoClient other(dev, 0x11, 50);
  try {
    (void)other.upload(0x1000, 0);
    FAIL("no node 0x11 exists");
  } catch (const SdoError& e) {
    UNSIGNED_LONGS_EQUAL(0x05040000, static_cast<std::uint32_t>(e.code()));
  }
}

TEST(ParamSim, SavedSetSurvivesRestartThroughFileStore) {
  const std::string path = "/tmp/bf_param_host_test_" + std::to_string(::getpid()) + ".rec";
  std::remove(path.c_str());
  {
    SimDevice dev(path);
    SdoClient c(dev, 0x10, 500);
    write_int(c, resolve("cell.f_ref_n"), fx::q16::lit(21.5).raw());
    write_int(c, resolve("store.all"), kSaveSignature);
  }
  {
    SimDevice dev(path);
    LONGS_EQUAL(static_cast<int>(RecordStatus::Ok), static_cast<int>(dev.node().last_load().status));
    LONGS_EQUAL(fx::q16::lit(21.5).raw(), dev.node().params().cell.f_ref_n.raw());
  }
  // Corrupt the file: the next start reports it and uses the defaults.
  {
    std::fstream f(path, std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(100);
    f.put('\x55');
  }
  {
    SimDevice dev(path);
    CHECK_TRUE(dev.node().store_corrupt());
    LONGS_EQUAL(app::default_cell_config().f_ref_n.raw(), dev.node().params().cell.f_ref_n.raw());
    LONGS_EQUAL(0x81, dev.node().error_register());
  }
  std::remove(path.c_str());
}

// SdoClient's block transfers against the firmware ParamNode over the virtual bus: the writable
// string rsi.sen_type (0x2503, 1..31 characters) as a block download with CRC (3 segments, the
// last with unused bytes), read back as a block upload, and as a normal upload; a value too long
// for the object is refused at the initiate (0x06070012).
TEST(ParamSim, BlockDownloadAndUploadOfAStringAgainstTheFirmwareNode) {
  SimDevice dev;
  SdoClient c(dev, 0x10, 500);
  const std::string text = "KRC4_sensor-ImFree_1";
  c.download_block(0x2503, 0, std::vector<std::uint8_t>(text.begin(), text.end()));
  auto v = c.upload_block(0x2503, 0);
  STRCMP_EQUAL(text.c_str(), std::string(v.begin(), v.end()).c_str());
  v = c.upload(0x2503, 0);
  STRCMP_EQUAL(text.c_str(), std::string(v.begin(), v.end()).c_str());
  v = c.upload_block(0x1008, 0, 1);  // one segment a sub-block
  STRCMP_EQUAL("beltforce", std::string(v.begin(), v.end()).c_str());
  try {
    c.download_block(0x2503, 0, std::vector<std::uint8_t>(40, 'x'));
    FAIL("a 40-character SENTYPE should have been refused");
  } catch (const SdoError& e) {
    UNSIGNED_LONGS_EQUAL(0x06070012, static_cast<std::uint32_t>(e.code()));
  }
  v = c.upload(0x2503, 0);
  STRCMP_EQUAL(text.c_str(), std::string(v.begin(), v.end()).c_str());
}

TEST_GROUP(ParamCli) {};

TEST(ParamCli, PrintsValuesAndAbortMeanings) {
  const std::string bin = std::string(BF_BIN_DIR) + "/beltforce";
  int st = -1;
  std::string out = run_cmd(bin + " param --sim get control.kp0 then set cell.f_ref_n 17.5 then get cell.f_ref_n", &st);
  LONGS_EQUAL(0, st);
  CHECK_TEXT(out.find("control.kp0 = 0.125 u/N") != std::string::npos, out.c_str());
  CHECK_TEXT(out.find("cell.f_ref_n = 17.5 N") != std::string::npos, out.c_str());
  out = run_cmd(bin + " param --sim nmt start then set cell.f_ref_n 16", &st);
  LONGS_EQUAL(1, st);
  CHECK_TEXT(out.find("data cannot be transferred or stored to the application") != std::string::npos, out.c_str());
  out = run_cmd(bin + " param --sim set control.kp0 11", &st);
  LONGS_EQUAL(1, st);
  CHECK_TEXT(out.find("value of parameter written too high") != std::string::npos, out.c_str());
  out = run_cmd(bin + " param --sim set fc1.e.points -9,-6,-3,0,3,6,9 then get fc1.e.points", &st);
  LONGS_EQUAL(0, st);
  CHECK_TEXT(out.find("fc1.e.points = -9, -6, -3, 0, 3, 6, 9 N") != std::string::npos, out.c_str());
  out = run_cmd(bin + " param --sim set rsi.sen_type Cell_7b then get rsi.sen_type", &st);  // segmented download
  LONGS_EQUAL(0, st);
  CHECK_TEXT(out.find("rsi.sen_type = Cell_7b") != std::string::npos, out.c_str());
  out = run_cmd(bin + " param get control.kp0", &st);  // no node given
  LONGS_EQUAL(1, st);
  out = run_cmd(bin + " param --sim bogus", &st);
  LONGS_EQUAL(1, st);
}

// A text parameter file (what `beltforce calib` writes, or `dump` prints) becomes the binary record
// beltforced --param-file loads: `load` writes it through the firmware's node (its checks decide),
// `save` stores it, and a fresh node booting from that file store runs the values. A refused line
// is named and nothing is stored.
TEST(ParamCli, ATextFileLoadsIntoTheRecordTheDaemonBootsFrom) {
  const std::string bin = std::string(BF_BIN_DIR) + "/beltforce";
  const bf::testing::ScratchDir dir("param_load");
  const std::string record = dir / "params.bin", text = dir / "cell.txt", bad = dir / "bad.txt", dumped = dir / "dump.txt";
  {
    std::ofstream f(text);
    f << "# from beltforce calib\ngravity.weight_n = 42.5\ngravity.cog_mm = 1.5, -2, 97.25\ncell.f_ref_n = 18\n";
  }
  int st = -1;
  std::string out = run_cmd(bin + " param --sim --store " + record + " load " + text + " then save", &st);
  LONGS_EQUAL_TEXT(0, st, out.c_str());
  CHECK_TEXT(out.find("3 parameters written") != std::string::npos, out.c_str());
  // What the daemon does at boot: a node on the same file store loads the record.
  SimDevice booted(record);
  SdoClient c(booted, 0x10, 1000);
  LONGS_EQUAL(bf::fx::q16::from_double(42.5).raw(), read_int(c, resolve("gravity.weight_n")));
  LONGS_EQUAL(bf::fx::q16::from_double(97.25).raw(), read_int(c, resolve("gravity.cog_mm[2]")));
  LONGS_EQUAL(bf::fx::q16::from_int(18).raw(), read_int(c, resolve("cell.f_ref_n")));
  // dump prints the stored set in the same form; loading it back changes nothing.
  out = run_cmd(bin + " param --sim --store " + record + " dump " + dumped + " then load " + dumped, &st);
  LONGS_EQUAL_TEXT(0, st, out.c_str());
  CHECK_TEXT(out.find("0 parameters written") != std::string::npos, out.c_str());
  std::ifstream d(dumped);
  const std::string dump((std::istreambuf_iterator<char>(d)), std::istreambuf_iterator<char>());
  CHECK_TEXT(dump.find("gravity.cog_mm = 1.5, -2, 97.25\n") != std::string::npos, dump.c_str());
  CHECK_TEXT(dump.find("cell.f_ref_n = 18\n") != std::string::npos, dump.c_str());
  // Out of range on line 3: refused with the file, line and abort meaning; the record keeps 18.
  {
    std::ofstream f(bad);
    f << "cell.f_ref_n = 20\n\ngravity.weight_n = 5000\n";
  }
  out = run_cmd(bin + " param --sim --store " + record + " load " + bad + " then save", &st);
  LONGS_EQUAL(1, st);
  CHECK_TEXT(out.find("bad.txt:3: gravity.weight_n") != std::string::npos, out.c_str());
  CHECK_TEXT(out.find("value of parameter written too high") != std::string::npos, out.c_str());
  SimDevice again(record);
  SdoClient c2(again, 0x10, 1000);
  LONGS_EQUAL(bf::fx::q16::from_int(18).raw(), read_int(c2, resolve("cell.f_ref_n")));
  out = run_cmd(bin + " param --sim load " + dir / "missing.txt", &st);
  CHECK(st != 0);
  CHECK_TEXT(out.find("cannot read") != std::string::npos, out.c_str());
}

// One version: the project version of the top-level CMakeLists.txt is what 0x100A serves and what
// both programs print (with the git commit when built from a checkout).
TEST(ParamCli, TheVersionComesFromTheBuild) {
  int st = -1;
  std::string out = run_cmd(std::string(BF_BIN_DIR) + "/beltforce param --sim get software_version", &st);
  LONGS_EQUAL_TEXT(0, st, out.c_str());
  STRCMP_CONTAINS(("software_version = " + std::string(BF_VERSION)).c_str(), out.c_str());
  // 0x1018:3: major << 16 | minor of the same version, computed here from the text independently
  unsigned major = 0, minor = 0;
  CHECK(std::sscanf(BF_VERSION, "%u.%u", &major, &minor) == 2);
  char rev[32];
  std::snprintf(rev, sizeof rev, "identity.revision = 0x%08X", (major << 16) | minor);
  out = run_cmd(std::string(BF_BIN_DIR) + "/beltforce param --sim get identity.revision", &st);
  LONGS_EQUAL_TEXT(0, st, out.c_str());
  STRCMP_CONTAINS(rev, out.c_str());
  out = run_cmd(std::string(BF_BIN_DIR) + "/beltforce --version", &st);
  LONGS_EQUAL(0, st);
  STRCMP_CONTAINS(("beltforce " + std::string(BF_VERSION)).c_str(), out.c_str());
  out = run_cmd(std::string(BF_BIN_DIR) + "/beltforced --version", &st);
  LONGS_EQUAL(0, st);
  STRCMP_CONTAINS(("beltforced " + std::string(BF_VERSION)).c_str(), out.c_str());
}
