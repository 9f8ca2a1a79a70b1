// The calibration CSV and the parameter file: formats of docs/calibration-csv.md and
// docs/gravity-compensation.md, and their error messages.
#include "host-tools/lib/calib/calib_csv.hpp"
#include "host-tools/lib/calib/param_file.hpp"
#include "host-tools/lib/calib/simulate.hpp"

#include <sstream>
#include <stdexcept>
#include <string>

#include <CppUTest/TestHarness.h>

using namespace bf::calib;

namespace {

std::string error_of(const std::string& text) {
  std::istringstream in(text);
  try {
    read_calib_csv(in);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

std::vector<Sample> parse(const std::string& text) {
  std::istringstream in(text);
  return read_calib_csv(in);
}

}  // namespace

TEST_GROUP(CalibCsv){};

TEST(CalibCsv, ReadsColumnsInAnyOrderCaseAndExtras) {
  const auto s = parse(
      "# taught 2026-12-12\r\n"
      "\n"
      "fz, FX ,Fy,tx,TY,Tz,c,B,a,note\r\n"
      "-44.9, 0.5, -0.25, 0.01, -0.02, 0.003, 10, 20.5, -30, first\r\n"
      "# a comment between rows\n"
      "1,2,3,4,5,6,7,8,9,x\n");
  CHECK_EQUAL(2u, s.size());
  DOUBLES_EQUAL(-30, s[0].abc_deg.x(), 0);
  DOUBLES_EQUAL(20.5, s[0].abc_deg.y(), 0);
  DOUBLES_EQUAL(10, s[0].abc_deg.z(), 0);
  DOUBLES_EQUAL(0.5, s[0].wrench[0], 0);
  DOUBLES_EQUAL(-0.25, s[0].wrench[1], 0);
  DOUBLES_EQUAL(-44.9, s[0].wrench[2], 0);
  DOUBLES_EQUAL(0.003, s[0].wrench[5], 0);
  CHECK_EQUAL(4, s[0].line);
  CHECK_EQUAL(6, s[1].line);
  DOUBLES_EQUAL(0, s[1].xyz_mm.norm(), 0);  // X, Y, Z are optional
}

TEST(CalibCsv, WriteThenReadRoundTrips) {
  const auto sim = simulate_samples(demo_params(), SimOptions{});
  std::ostringstream out;
  write_calib_csv(out, sim);
  const auto back = parse(out.str());
  CHECK_EQUAL(sim.size(), back.size());
  for (std::size_t i = 0; i < sim.size(); ++i) {
    CHECK((sim[i].abc_deg - back[i].abc_deg).cwiseAbs().maxCoeff() <= 5e-6);
    CHECK((sim[i].wrench.head<3>() - back[i].wrench.head<3>()).cwiseAbs().maxCoeff() <= 5e-6);
    CHECK((sim[i].wrench.tail<3>() - back[i].wrench.tail<3>()).cwiseAbs().maxCoeff() <= 5e-7);
    CHECK((sim[i].xyz_mm - back[i].xyz_mm).cwiseAbs().maxCoeff() <= 5e-4);
  }
}

TEST(CalibCsv, MissingColumnIsNamed) {
  const std::string e = error_of("# x\nA,B,C,Fx,Fy,Fz,Tx,Tz\n1,2,3,4,5,6,7,8\n");
  STRCMP_EQUAL("line 2: header lacks column 'Ty' (need A,B,C,Fx,Fy,Fz,Tx,Ty,Tz; see docs/calibration-csv.md)", e.c_str());
}

TEST(CalibCsv, DuplicateColumnIsRefused) {
  CHECK(error_of("A,B,C,Fx,Fy,Fz,Tx,Ty,Tz,fx\n").find("line 1: column 'Fx' appears twice") == 0);
}

TEST(CalibCsv, WrongFieldCountNamesTheLine) {
  STRCMP_EQUAL("line 3: 8 fields, the header has 9",
               error_of("A,B,C,Fx,Fy,Fz,Tx,Ty,Tz\n1,2,3,4,5,6,7,8,9\n1,2,3,4,5,6,7,8\n").c_str());
  STRCMP_EQUAL("line 2: 10 fields, the header has 9", error_of("A,B,C,Fx,Fy,Fz,Tx,Ty,Tz\n1,2,3,4,5,6,7,8,9,\n").c_str());
}

TEST(CalibCsv, NonNumbersAndNonFiniteValuesNameLineAndColumn) {
  STRCMP_EQUAL("line 2, column 'Fz': '4.5N' is not a decimal number",
               error_of("A,B,C,Fx,Fy,Fz,Tx,Ty,Tz\n1,2,3,4,5,4.5N,7,8,9\n").c_str());
  STRCMP_EQUAL("line 2, column 'B': '' is not a decimal number", error_of("A,B,C,Fx,Fy,Fz,Tx,Ty,Tz\n1,,3,4,5,6,7,8,9\n").c_str());
  STRCMP_EQUAL("line 2, column 'Tx': 'nan' is not a decimal number",
               error_of("A,B,C,Fx,Fy,Fz,Tx,Ty,Tz\n1,2,3,4,5,6,nan,8,9\n").c_str());
  STRCMP_EQUAL("line 2, column 'A': 'inf' is not a decimal number", error_of("A,B,C,Fx,Fy,Fz,Tx,Ty,Tz\ninf,2,3,4,5,6,7,8,9\n").c_str());
  STRCMP_EQUAL("line 2, column 'A': '1e999' is not a decimal number",
               error_of("A,B,C,Fx,Fy,Fz,Tx,Ty,Tz\n1e999,2,3,4,5,6,7,8,9\n").c_str());
}

// Issue 14: strtod took "0x10" as 16 and angles of 1e6 degrees went through.
TEST(CalibCsv, HexadecimalAndAnglesBeyondATurnAreRefused) {
  STRCMP_EQUAL("line 2, column 'Fx': '0x10' is not a decimal number",
               error_of("A,B,C,Fx,Fy,Fz,Tx,Ty,Tz\n1,2,3,0x10,5,6,7,8,9\n").c_str());
  STRCMP_EQUAL("line 2, column 'B': 1e6 deg is outside +-360 deg", error_of("A,B,C,Fx,Fy,Fz,Tx,Ty,Tz\n1,1e6,3,4,5,6,7,8,9\n").c_str());
  CHECK_EQUAL(1u, parse("A,B,C,Fx,Fy,Fz,Tx,Ty,Tz\n-360,360,0,4,5,6,7,8,9\n").size());
}

// A spreadsheet's export: a byte-order mark and quoted fields are read; another separator is named.
TEST(CalibCsv, SpreadsheetExportsAreReadOrTheSeparatorIsNamed) {
  const auto s = parse("\xEF\xBB\xBF\"A\",\"B\",\"C\",\"Fx\",\"Fy\",\"Fz\",\"Tx\",\"Ty\",\"Tz\"\n\"1\",2,3,4,5,6,7,8,9\n");
  CHECK_EQUAL(1u, s.size());
  DOUBLES_EQUAL(1.0, s[0].abc_deg[0], 0.0);
  STRCMP_EQUAL("line 1: the fields are separated by ';'; the file must use ',' (docs/calibration-csv.md)",
               error_of("A;B;C;Fx;Fy;Fz;Tx;Ty;Tz\n1;2;3;4;5;6;7;8;9\n").c_str());
  STRCMP_EQUAL("line 1: the fields are separated by tabs; the file must use ',' (docs/calibration-csv.md)",
               error_of("A\tB\tC\tFx\tFy\tFz\tTx\tTy\tTz\n").c_str());
}

TEST(CalibCsv, EmptyInputHasNoHeader) {
  CHECK(error_of("# only a comment\n\n").find("no header line") == 0);
}

TEST(CalibCsv, MissingFileIsNamed) {
  try {
    read_calib_csv_file("/nonexistent/poses.csv");
    FAIL("no exception");
  } catch (const std::invalid_argument& e) {
    STRCMP_EQUAL("cannot open '/nonexistent/poses.csv'", e.what());
  }
}

TEST_GROUP(CalibParamFile){};

TEST(CalibParamFile, WriteThenReadRoundTrips) {
  GravityParams p = demo_params();
  p.sensor_abc_deg = {90, 0, 0};
  p.belt_abc_deg = {12.5, -3, 180};
  std::stringstream io;
  write_param_file(io, p, "test");
  const std::string text = io.str();
  CHECK(text.find("gravity.weight_n = 45.000000\n") != std::string::npos);
  CHECK(text.find("gravity.zero = 1.200000, -0.800000, 2.500000, 0.050000, -0.030000, 0.020000\n") != std::string::npos);
  CHECK(text.find("gravity.cog_mm = 3.000000, -2.000000, 85.000000\n") != std::string::npos);
  CHECK(text.find("gravity.base_tilt_x_deg = 1.500000\n") != std::string::npos);
  CHECK(text.find("belt.abc_deg = 12.500000, -3.000000, 180.000000\n") != std::string::npos);
  const GravityParams q = read_param_file(io);
  DOUBLES_EQUAL(p.weight_n, q.weight_n, 1e-6);
  CHECK((p.f0 - q.f0).norm() < 1e-6 && (p.m0 - q.m0).norm() < 1e-6 && (p.cog_mm - q.cog_mm).norm() < 1e-6);
  CHECK((p.belt_abc_deg - q.belt_abc_deg).norm() < 1e-6 && (p.sensor_abc_deg - q.sensor_abc_deg).norm() < 1e-6);
  DOUBLES_EQUAL(p.tilt_y_deg, q.tilt_y_deg, 1e-6);
}

TEST(CalibParamFile, CommandLineForBeltforceParam) {
  GravityParams p = demo_params();
  const std::string c = param_commands(p);
  CHECK(c.find("set gravity.zero 1.200000,-0.800000,2.500000,0.050000,-0.030000,0.020000 then ") == 0);
  CHECK(c.find(" then set gravity.weight_n 45.000000 then set gravity.cog_mm 3.000000,-2.000000,85.000000") !=
        std::string::npos);
}

TEST(CalibParamFile, OtherModulesNamesAreIgnoredUnknownGravityNamesRefused) {
  std::istringstream ok("control.kp0 = 0.1\n  gravity.weight_n=12.5  \n# c\n");
  DOUBLES_EQUAL(12.5, read_param_file(ok).weight_n, 0);
  std::istringstream bad("gravity.weight_n = 1\ngravity.mass_kg = 2\n");
  try {
    read_param_file(bad);
    FAIL("no exception");
  } catch (const std::invalid_argument& e) {
    STRCMP_EQUAL("line 2: unknown parameter 'gravity.mass_kg'", e.what());
  }
  std::istringstream count("gravity.cog_mm = 1, 2\n");
  try {
    read_param_file(count);
    FAIL("no exception");
  } catch (const std::invalid_argument& e) {
    STRCMP_EQUAL("line 1: 'gravity.cog_mm' wants 3 value(s), got 2", e.what());
  }
  std::istringstream element("gravity.cog_mm[2] = 85\ngravity.zero[5]=0.25\n");
  const GravityParams el = read_param_file(element);
  DOUBLES_EQUAL(85, el.cog_mm.z(), 0);
  DOUBLES_EQUAL(0.25, el.m0.z(), 0);
  std::istringstream bad_el("gravity.cog_mm[3] = 1\n");
  CHECK_THROWS(std::invalid_argument, read_param_file(bad_el));
  std::istringstream nonum("gravity.weight_n = heavy\n");
  CHECK_THROWS(std::invalid_argument, read_param_file(nonum));
  std::istringstream noeq("gravity.weight_n 3\n");
  CHECK_THROWS(std::invalid_argument, read_param_file(noeq));
}
