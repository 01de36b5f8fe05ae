// The design-document reader (Boost.JSON) and the controllers built from `flexjoint design
// ... --json` (design_json.hpp): valid documents, malformed ones, versions, missing fields
// and wrong sizes.
#include <doctest/doctest.h>

#include <cmath>
#include <cstdio>
#include <string>

#include "flexjoint/design_json.hpp"
#include "flexjoint/motor_controllers.hpp"
#include "test_util.hpp"

long flexjoint_test_alloc_count();  // defined in test_alloc.cpp

using namespace flexjoint;

namespace {

using flexjoint_test::contains;
using flexjoint_test::error_of;

// `flexjoint design dob --num 1 --den 2.3 0.01 0 --q kim:3-2 --tau 0.01 --ts 0.002
//  --method tustin --json`, shortened to the fields the motor DOB reads.
const char* kKim32 = R"({
  "pn": {"num": [0.4347826086956522], "den": [1.0, 0.004347826086956522, 0.0]},
  "q_spec": "kim:3-2", "tau": 0.01, "ts": 0.002, "method": "tustin+backward_euler",
  "ss": {"c": {"A": [[1.0]], "B": [[1.0]], "C": [[4600.0]], "D": [[71299.99999999999]]}},
  "c1": 689.9899999999999,
  "c_z": {"num": [71299.99999999999, -66699.99999999999], "den": [1.0, -1.0]},
  "c_z_method": "tustin", "warnings": []
})";

// `flexjoint design dob --num 0.095 --den 1 0 -5.57 --q Q20 --tau 0.2 --ts 0.01 --json`
const char* kQ20 = R"({
  "ts": 0.01, "q_spec": "Q20", "tau": 0.2, "pn_inv_q_improper": false,
  "q_z": {"num": [0.001209104274250361, 0.0011694647602812358],
          "den": [1.0, -1.9024588490014285, 0.90483741803596]},
  "ss": {"q": {"A": [[0.9852800759071356, 0.03405065140641841],
                     [-0.03405065140641892, 0.917178773094296]],
               "B": [[-0.13281728362816306], [-0.12818473604962913]],
               "C": [[-0.13281728362818282, 0.1281847360496531]], "D": [[0.0]]},
         "pn_inv_q": {"A": [[0.925993031710027, 0.025236392792245477],
                            [-0.025236392789131604, 0.9764658172913983]],
                      "B": [[-5.099476209840472], [-0.7636932042781052]],
                      "C": [[5.099476209839786, -0.7636932043959117]],
                      "D": [[263.1578947368421]]}},
  "warnings": ["a warning"]
})";

std::string replace(std::string s, const std::string& from, const std::string& to) {
  const auto at = s.find(from);
  REQUIRE(at != std::string::npos);
  return s.replace(at, from.size(), to);
}

}  // namespace

TEST_CASE("JSON: valid documents") {
  const Json j = parse_json(
      R"( {"a": [1, -2.5e3, 0, -0, 1E-2, 0.5], "s": "x\"\\\/\b\f\n\r\t\u00e9\ud83d\ude00",
           "t": true, "f": false, "n": null, "o": {}, "e": [], "nested": {"k": [[]]}} )");
  REQUIRE(j.is_object());
  const auto& a = j.find("a")->as_array();
  REQUIRE(a.size() == 6);
  CHECK(a[0].as_number() == 1.0);
  CHECK(a[1].as_number() == -2500.0);
  CHECK(std::signbit(a[3].as_number()));
  CHECK(a[4].as_number() == 0.01);
  CHECK(j.find("s")->as_string() == "x\"\\/\b\f\n\r\t\xc3\xa9\xf0\x9f\x98\x80");
  CHECK(j.find("t")->as_bool());
  CHECK_FALSE(j.find("f")->as_bool());
  CHECK(j.find("n")->is_null());
  CHECK(j.find("o")->as_object().empty());
  CHECK(j.find("e")->as_array().empty());
  CHECK(j.find_path("nested.k")->as_array().size() == 1);
  CHECK(j.find_path("nested.missing") == nullptr);
  CHECK(j.find("missing") == nullptr);
  // member order is kept; doubles round-trip exactly (Python's repr of floats)
  CHECK(j.as_object()[0].first == "a");
  CHECK(parse_json("0.1").as_number() == 0.1);
  CHECK(parse_json("689.9899999999999").as_number() == 689.9899999999999);
  CHECK(parse_json("1e-400").as_number() == 0.0);
  CHECK(parse_json("\"caf\xc3\xa9\"").as_string() == "caf\xc3\xa9");
  CHECK(error_of([] { parse_json("1").as_string(); }) ==
        "JSON value: expected a string, got a number");
}

TEST_CASE("JSON: malformed documents name the place and what was expected") {
  // Boost.JSON checks the syntax; the message names the line, the column and the byte
  const auto err = [](const char* text) { return error_of([&] { parse_json(text, "d.json"); }); };
  CHECK(err("{\"a\": 1,}") == "d.json:1:9: invalid JSON (syntax error), got '}'");
  CHECK(err("[1, 2,]") == "d.json:1:7: invalid JSON (syntax error), got ']'");
  CHECK(err("{\"a\": 1\n \"b\": 2}") == "d.json:2:2: invalid JSON (syntax error), got '\"'");
  CHECK(err("[1 2]") == "d.json:1:4: invalid JSON (syntax error), got '2'");
  CHECK(err("{\"a\" 1}") == "d.json:1:6: invalid JSON (syntax error), got '1'");
  CHECK(err("{a: 1}") == "d.json:1:2: invalid JSON (syntax error), got 'a'");
  CHECK(err("") == "d.json:1:1: expected a JSON value, got end of input");
  CHECK(err("  \n ") == "d.json:2:2: expected a JSON value, got end of input");
  CHECK(err("{\"a\": ") == "d.json:1:7: incomplete JSON: the text ends inside a value");
  CHECK(err("[1, 2") == "d.json:1:6: incomplete JSON: the text ends inside a value");
  CHECK(err("{} {}") == "d.json:1:4: expected end of input after the JSON value, got '{'");
  CHECK(err("\"abc") == "d.json:1:5: incomplete JSON: the text ends inside a value");
  CHECK(err("\"a\tb\"") == "d.json:1:3: invalid JSON (syntax error), got byte 0x09");
  CHECK(err("\"\\x\"") == "d.json:1:3: invalid JSON (syntax error), got 'x'");
  CHECK(err("\"\\u12g4\"") == "d.json:1:6: invalid JSON (expected hex digit), got 'g'");
  CHECK(contains(err("\"\\ud83d\""), "d.json:1:8: invalid JSON"));  // unpaired surrogate
  CHECK(err("\"\xff\"") == "d.json:1:2: invalid JSON (syntax error), got byte 0xff");
  CHECK(err("{\"a\": 1, \"a\": 2}") == "d.json:1:12: duplicate member name \"a\"");
  CHECK(err("[01]") == "d.json:1:3: invalid JSON (syntax error), got '1'");
  CHECK(err("[1.]") == "d.json:1:4: invalid JSON (syntax error), got ']'");
  CHECK(err("[.5]") == "d.json:1:2: invalid JSON (syntax error), got '.'");
  CHECK(err("[+1]") == "d.json:1:2: invalid JSON (syntax error), got '+'");
  CHECK(err("[1e]") == "d.json:1:4: invalid JSON (syntax error), got ']'");
  CHECK(err("[-]") == "d.json:1:3: invalid JSON (syntax error), got ']'");
  CHECK(err("[1e400]") == "d.json:1:7: a number out of the range of a double");
  CHECK(err("[NaN]") ==
        "d.json:1:2: invalid JSON (syntax error), got 'N' (NaN and Infinity are not JSON)");
  CHECK(err("[Infinity]") ==
        "d.json:1:2: invalid JSON (syntax error), got 'I' (NaN and Infinity are not JSON)");
  CHECK(err("[tru]") == "d.json:1:2: invalid JSON (syntax error), got 't'");
  CHECK(err("// comment\n{}") == "d.json:1:1: invalid JSON (syntax error), got '/'");
  CHECK(contains(err(std::string(300, '[').c_str()), "nested deeper than 64"));
  // parse errors are std::invalid_argument
  CHECK_THROWS_AS(parse_json("{"), std::invalid_argument);
}

TEST_CASE("JSON files: text or path, unreadable files named") {
  CHECK(load_json("  {\"a\": 1}").find("a")->as_number() == 1.0);
  CHECK(json_source("[1]") == "JSON text");
  CHECK(json_source("x.json") == "x.json");
  CHECK(error_of([] { load_json("/nonexistent/kim.json"); }) ==
        "cannot read design file '/nonexistent/kim.json': No such file or directory");
  const std::string path = "flexjoint_test_design_json.json";
  std::FILE* f = std::fopen(path.c_str(), "w");
  REQUIRE(f);
  std::fputs("{\"ts\": 0.001,\n \"x\": [1, 2,]}", f);
  std::fclose(f);
  CHECK(error_of([&] { load_json(path); }) == path + ":2:13: invalid JSON (syntax error), got ']'");
  std::remove(path.c_str());
}

TEST_CASE("discrete filters come from the document's state space, never from num/den") {
  const DiscreteSS ss = discrete_ss_from_json(kQ20, "ss.q");
  CHECK(ss.order() == 2);
  CHECK(ss.dc_gain() == doctest::Approx(1.0).epsilon(1e-12));
  // a transfer function is refused, naming the field that holds its realisation
  CHECK(error_of([] { discrete_ss_from_json(kQ20, "q_z"); }) ==
        "JSON text: field \"q_z\": expected a state-space filter {\"A\", \"B\", \"C\", \"D\"}: "
        "the design document carries the realisation of each discrete filter in \"ss.q\" (C++ "
        "does not realise a transfer function), got a transfer function {\"num\", \"den\"}");
  // static gains: "A": [] (how flexjoint design prints them)
  const DiscreteSS g = discrete_ss_from_json(
      parse_json(R"({"A": [], "B": [], "C": [[]], "D": [[22999.999999999996]]})"), "ss.c");
  CHECK(g.order() == 0);
  CHECK(g.dc_gain() == 22999.999999999996);
  // flat B and C, scalar D
  const DiscreteSS flat =
      discrete_ss_from_json(parse_json(R"({"A": [[0.5]], "B": [1], "C": [0.5], "D": 0})"), "f");
  CHECK(flat.dc_gain() == doctest::Approx(1.0));
}

TEST_CASE("design documents: version 2, version 1 (no version), newer ones refused") {
  const std::string v2 =
      replace(kQ20, "{", R"({"schema": "flexjoint.design", "version": 2, "kind": "dob",)");
  CHECK(classic_dob_design_from_json(v2).q.order() == 2);
  CHECK(classic_dob_design_from_json(kQ20).q.order() == 2);  // version 1
  CHECK(error_of([&] {
          classic_dob_design_from_json(replace(v2, "\"version\": 2", "\"version\": 3"));
        }) ==
        "JSON text: field \"version\": expected 1 or 2 (this reader knows design documents up "
        "to version 2; a newer flexjoint wrote this one), got the number 3");
  CHECK(error_of([&] {
          motor_dob_design_from_json(replace(v2, "\"version\": 2", "\"version\": \"2\""));
        }) ==
        "JSON text: field \"version\": expected 1 or 2 (this reader knows design documents up "
        "to version 2; a newer flexjoint wrote this one), got the string \"2\"");
  CHECK(
      error_of([&] { discrete_ss_from_json(replace(v2, "flexjoint.design", "other"), "ss.q"); }) ==
      "JSON text: field \"schema\": expected \"flexjoint.design\" (a flexjoint design "
      "document), got the string \"other\"");
}

TEST_CASE("discrete filters: wrong sizes and types name the field") {
  const auto err = [](const char* text) {
    return error_of([&] { discrete_ss_from_json(parse_json(text), "ss.q", "q.json"); });
  };
  CHECK(err(R"({"A": [[1, 2]], "B": [[1]], "C": [[1]], "D": [[0]]})") ==
        "q.json: field \"ss.q.A\": expected a square matrix (a list of rows of numbers; [] for a "
        "static gain), got a 1 x 2 matrix");
  CHECK(err(R"({"A": [[1, 0], [0]], "B": [[1]], "C": [[1]], "D": [[0]]})") ==
        "q.json: field \"ss.q.A\": expected a square matrix (a list of rows of numbers; [] for a "
        "static gain), got rows of 2 and 1 values");
  CHECK(err(R"({"A": [[1]], "B": [[1], [2]], "C": [[1]], "D": [[0]]})") ==
        "q.json: field \"ss.q.B\": expected a column of 1 numbers ([[b1], [b2], ...], one per "
        "state of A), got a 2 x 1 matrix");
  CHECK(err(R"({"A": [[1]], "B": [[1]], "C": [[1, 2]], "D": [[0]]})") ==
        "q.json: field \"ss.q.C\": expected a row of 1 numbers ([[c1, c2, ...]], one per state "
        "of A), got a 1 x 2 matrix");
  CHECK(err(R"({"A": [[1]], "B": [[1]], "C": [[1]], "D": [[0, 1]]})") ==
        "q.json: field \"ss.q.D\": expected the direct feedthrough: a number or [[d]], got a 1 x "
        "2 matrix");
  CHECK(err(R"({"A": [[1]], "B": [[1]], "C": [["x"]], "D": [[0]]})") ==
        "q.json: field \"ss.q.C\": expected a row of 1 numbers ([[c1, c2, ...]], one per state "
        "of A), got the string \"x\" at index 0");
  CHECK(err(R"({"A": [[1]], "B": [[1]], "D": [[0]]})") ==
        "q.json: field \"ss.q.C\" is missing (expected the C of the state-space filter)");
  CHECK(err(R"({"x": 1})") ==
        "q.json: field \"ss.q.A\" is missing (expected a discrete filter: {\"A\", \"B\", \"C\", "
        "\"D\"} (state space))");
  CHECK(err("[1]") ==
        "q.json: field \"ss.q\": expected a discrete filter: {\"A\", \"B\", \"C\", \"D\"} (state "
        "space), got an array of 1 values");
  CHECK(error_of([] { discrete_ss_from_json(kQ20, "q_z_ss"); }) ==
        "JSON text: field \"q_z_ss\" is missing (expected a discrete filter ({\"A\", \"B\", "
        "\"C\", \"D\"}))");
}

TEST_CASE("motor DOB from a Kim & Chung design") {
  auto pd = std::make_shared<MotorPD>(Vec::Constant(2, 50.0), Vec::Constant(2, 5.0));
  const MotorDobDesign d = motor_dob_design_from_json(kKim32);
  CHECK(d.Bn == doctest::Approx(2.3).epsilon(1e-15));
  CHECK(d.Dn == doctest::Approx(0.01).epsilon(1e-13));
  CHECK(d.c1 == 689.9899999999999);
  CHECK(d.ts == 0.002);
  CHECK(d.q_spec == "kim:3-2");
  CHECK(d.tau == 0.01);
  CHECK(d.C0.order() == 1);
  CHECK(d.warnings.empty());
  auto dob = motor_dob_from_json(pd, kKim32);
  CHECK(dob->n() == 2);
  CHECK(dob->estimated_feedback());
  MotorDobOptions measured;
  measured.estimated_feedback = false;
  CHECK_FALSE(motor_dob_from_json(pd, kKim32, measured)->estimated_feedback());
  // no "ss.c": refused (C0(z) is not realised from "c_z" in C++)
  const std::string no_ss = replace(
      kKim32,
      R"("ss": {"c": {"A": [[1.0]], "B": [[1.0]], "C": [[4600.0]], "D": [[71299.99999999999]]}},)",
      "");
  CHECK(error_of([&] { motor_dob_design_from_json(no_ss); }) ==
        "JSON text: field \"ss.c\" is missing (expected C0(z) as a state-space filter of a Kim "
        "& Chung design: flexjoint design dob|qfilter --q kim:ORDER --ts TS --json)");
  // design_period_steps: ts / h must be an integer
  CHECK(design_period_steps(d.ts, 1e-4) == 20);
  CHECK(error_of([] { design_period_steps(0.002, 3e-4); }) ==
        "design_period_steps: the design's ts = 0.002 s is not an integer multiple of the "
        "physics step h = 0.0003 s (ts / h = 6.666666667)");
}

TEST_CASE("motor DOB: missing fields, wrong nominal plants, qfilter designs") {
  auto pd = std::make_shared<MotorPD>(Vec::Constant(1, 50.0), Vec::Constant(1, 5.0));
  const auto err = [&](const std::string& text, const MotorDobOptions& o = {}) {
    return error_of([&] { motor_dob_from_json(pd, text, o); });
  };
  CHECK(err(replace(kKim32, R"("c1": 689.9899999999999,)", "")) ==
        "JSON text: field \"c1\" is missing (expected a number, the gain on the velocity error "
        "[N m s/rad] of a Kim & Chung design: flexjoint design dob|qfilter --q kim:ORDER --ts TS "
        "--json)");
  CHECK(err(replace(kKim32, R"("ts": 0.002,)", "")) ==
        "JSON text: field \"ts\" is missing (expected the sampling period [s] (> 0): design with "
        "--ts)");
  CHECK(err(replace(kKim32, R"("ts": 0.002,)", R"("ts": "2 ms",)")) ==
        "JSON text: field \"ts\": expected the sampling period [s] (> 0): design with --ts, got "
        "the string \"2 ms\"");
  CHECK(err(replace(kKim32, R"("c1": 689.9899999999999,)", R"("c1": [1],)")) ==
        "JSON text: field \"c1\": expected a number, the gain on the velocity error [N m s/rad] "
        "of a Kim & Chung design: flexjoint design dob|qfilter --q kim:ORDER --ts TS --json, got "
        "an array of 1 values");
  CHECK(err(replace(kKim32, R"("C": [[4600.0]])", R"("C": [[4600.0, 1.0]])")) ==
        "JSON text: field \"ss.c.C\": expected a row of 1 numbers ([[c1, c2, ...]], one per "
        "state of A), got a 1 x 2 matrix");
  // a classic (non-Kim) plant as the nominal motor
  CHECK(err(replace(kKim32, "[1.0, 0.004347826086956522, 0.0]", "[1.0, 0.0, -5.57]")) ==
        "JSON text: field \"pn.den\": expected the nominal motor 1 / (B_n s^2 + D_n s): "
        "{\"num\": [b], \"den\": [a2, a1, 0]}, got a constant term -5.57");
  MotorDobOptions other;
  other.Bn = 2.0;
  CHECK(err(kKim32, other) ==
        "JSON text: field \"pn\": expected B_n = MotorDobOptions::Bn = 2, got B_n = 2.3");
  // a qfilter design has no "pn": B_n and D_n come from the options
  const std::string qf = replace(
      kKim32, R"("pn": {"num": [0.4347826086956522], "den": [1.0, 0.004347826086956522, 0.0]},)",
      "");
  CHECK(contains(err(qf), "JSON text: field \"pn\" is missing (expected the nominal motor"));
  MotorDobOptions given;
  given.Bn = 2.3;
  given.Dn = 0.01;
  CHECK(motor_dob_from_json(pd, qf, given)->n() == 1);
  // not an object, an unreadable file, a null inner block
  CHECK(err("[]") ==
        "JSON text: expected a JSON object (the output of flexjoint design ... --json), got an "
        "array of 0 values");
  CHECK(err("missing.json") == "cannot read design file 'missing.json': No such file or directory");
  CHECK(error_of([] { motor_dob_from_json(nullptr, kKim32); }) ==
        "motor_dob_from_json: inner: expected a block, got null");
  // per-joint designs: one per joint, one period
  const MotorDobDesign d = motor_dob_design_from_json(kKim32);
  MotorDobDesign e = d;
  e.ts = 0.001;
  auto pd2 = std::make_shared<MotorPD>(Vec::Constant(2, 50.0), Vec::Constant(2, 5.0));
  CHECK(make_motor_dob(pd2, {d, d})->n() == 2);
  CHECK(error_of([&] { make_motor_dob(pd2, {d}); }) ==
        "make_motor_dob: 1 designs, expected one per joint of the inner block (2)");
  CHECK(error_of([&] {
          make_motor_dob(pd2, {d, e});
        }) ==
        "make_motor_dob: joint 1's design has ts = 0.001 s, joint 0's 0.002 s (expected one "
        "period)");
}

TEST_CASE("classic DOB from a design of flexjoint design dob") {
  auto pd = std::make_shared<MotorPD>(Vec::Constant(1, 70.0), Vec::Constant(1, 10.0));
  const ClassicDobDesign d = classic_dob_design_from_json(kQ20);
  CHECK(d.ts == 0.01);
  CHECK(d.q.order() == 2);
  CHECK(d.pn_inv_q.order() == 2);
  CHECK(d.warnings == std::vector<std::string>{"a warning"});
  CHECK(classic_dob_from_json(pd, kQ20)->n() == 1);
  CHECK(error_of([&] { classic_dob_from_json(pd, kKim32); }) ==
        "JSON text: field \"ss.q\" is missing (expected Q(z) as a state-space filter of "
        "flexjoint design dob ... --ts TS --json)");
  CHECK(error_of([&] {
          classic_dob_from_json(
              pd, replace(kQ20, "\"pn_inv_q_improper\": false", "\"pn_inv_q_improper\": true"));
        }) ==
        "JSON text: field \"pn_inv_q_improper\": expected false: the classic DOB runs a "
        "proper Pn^-1 Q(z) (a Kim & Chung design runs C(z) in the motor-side DOB: "
        "motor_dob_from_json), got true");
}

TEST_CASE("a motor DOB from JSON steps a bare bus without allocation (real-time use)") {
  // as in cpp/examples/realtime_loop.cpp: no simulator, the caller owns the bus
  auto pd = std::make_shared<MotorPD>(Vec::Constant(2, 50.0), Vec::Constant(2, 5.0));
  std::shared_ptr<Block> dob = motor_dob_from_json(pd, kKim32);
  Bus bus;
  bus.resize(2);
  dob->configure(0.002);
  dob->connect(channel::always_provided);
  dob->reset(bus);
  const auto sample = [&](int k) {
    bus.t = 0.002 * k;
    for (int i = 0; i < 2; ++i) {
      bus.y.theta[i] = 0.01 * std::sin(0.01 * k + i);
      bus.y.dtheta[i] = 0.01 * std::cos(0.01 * k + i);
      bus.y.tau_s[i] = 0.5 * std::sin(0.02 * k);
      bus.q_d[i] = 0.1;
    }
  };
  for (int k = 0; k < 10; ++k) sample(k), dob->step(bus);  // warm-up
  const long before = flexjoint_test_alloc_count();
  double sum = 0.0;
  for (int k = 10; k < 1010; ++k) {
    sample(k);
    dob->step(bus);
    sum += bus.u[0] + bus.u[1];
  }
  CHECK(flexjoint_test_alloc_count() == before);
  CHECK(std::isfinite(sum));
}

TEST_CASE("design reader limits: size, values, depth and filter order, each with a place") {
  const auto err = [](const std::string& text) {
    return error_of([&] { parse_json(text, "d.json"); });
  };
  // 10^5 nested arrays: refused at the 65th level, not a stack overflow
  CHECK(err(std::string(100000, '[')) ==
        "d.json:1:65: arrays and objects nested deeper than 64 levels (the design reader's "
        "limit)");
  std::string deep_ok = std::string(64, '[') + std::string(64, ']');
  CHECK_NOTHROW(parse_json(deep_ok));
  // a document over 1 MiB (padding with blanks is valid JSON)
  std::string big = "[1]" + std::string(kMaxJsonBytes, ' ');
  CHECK(err(big) ==
        "d.json:1:1048577: the document is longer than 1048576 bytes (the design reader's limit)");
  // more than 2^18 values in fewer than 1 MiB
  std::string many = "[";
  for (int k = 0; k < 300000; ++k) many += "0,";
  many += "0]";
  REQUIRE(many.size() < kMaxJsonBytes);
  CHECK(contains(err(many), "more than 262144 values in the document"));
  CHECK(contains(err(many), "d.json:1:524289:"));  // just after the 262145th value
  // an order-300 state space: refused before the filter is built
  std::string row = "[0";
  for (int k = 1; k < 300; ++k) row += ",0";
  row += "]";
  std::string A = "[" + row;
  for (int k = 1; k < 300; ++k) A += "," + row;
  A += "]";
  const std::string big_ss = "{\"q\": {\"A\": " + A + ", \"B\": [], \"C\": [], \"D\": 0}}";
  CHECK(contains(error_of([&] { discrete_ss_from_json(big_ss, "q"); }),
                 "JSON text: field \"q.A\": expected at most 256 states (the reader's limit)"));
  // a design file over the limit is read no further than the limit
  const std::string path = "flexjoint_test_design_big.json";
  std::FILE* f = std::fopen(path.c_str(), "w");
  REQUIRE(f);
  std::fputs(big.c_str(), f);
  std::fputs("        ", f);
  std::fclose(f);
  CHECK(error_of([&] { load_json(path); }) ==
        path + ":1:1048577: the document is longer than 1048576 bytes (the design reader's limit)");
  std::remove(path.c_str());
}
