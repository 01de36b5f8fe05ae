// Controllers built from the designs that `flexjoint design ... --json` prints, so that a
// C++ program (a ros2_control controller, an EtherCAT master's cyclic task) never retypes a
// gain:
//
//   flexjoint design dob --num 1 --den 2.3 0.01 0 --q kim:3-2 --tau 0.01 --ts 0.002
//       --method tustin --json > kim.json          (one command line)
//   auto dob = flexjoint::motor_dob_from_json(pd, "kim.json");       // once, at start-up
//   ... dob->step(bus) every 2 ms: allocation free (dob.hpp)
//
// The JSON is the design document of flexjoint.design.document (docs/design.md: "schema"
// "flexjoint.design", "version" 2; an object without them is version 1), parsed by
// Boost.JSON, strictly (RFC 8259: no comments, no trailing commas, no NaN/Infinity, no
// duplicate keys, one value per document).  Every error is a
// std::invalid_argument whose message names where it comes from and what was expected:
//   kim.json:3:17: invalid JSON (syntax error), got ']'
//   kim.json: field "ss.c.A": expected a square matrix (a list of rows of numbers), got 2 x 3
// Reading happens at configuration time; nothing here is meant for the real-time path.
//
// Limits (a design file is untrusted input): a document has at most kMaxJsonBytes bytes,
// kMaxJsonValues values and kMaxJsonDepth levels of nested arrays/objects; a filter has at
// most kMaxFilterOrder states.  Passing one is a std::invalid_argument naming the place
// ("x.json:1:65: arrays and objects nested deeper than 64 levels ..."), as is running out
// of memory while parsing: no std::bad_alloc leaves the reader.
#pragma once
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "flexjoint/block.hpp"
#include "flexjoint/dfilter.hpp"
#include "flexjoint/dob.hpp"

namespace flexjoint {

constexpr std::size_t kMaxJsonBytes = std::size_t(1) << 20;   // 1 MiB
constexpr std::size_t kMaxJsonValues = std::size_t(1) << 18;  // 262144
constexpr int kMaxJsonDepth = 64;
constexpr long kMaxFilterOrder = 256;
// The design document this reader knows (flexjoint.design.document, docs/design.md): its
// "schema" and newest "version"; an object without them is read as version 1.
constexpr const char* kDesignSchema = "flexjoint.design";
constexpr int kDesignVersion = 2;

// ---- JSON values ------------------------------------------------------------------------

// One parsed JSON value.  Object members keep their document order.
class Json {
 public:
  enum class Type { Null, Bool, Number, String, Array, Object };
  using Array = std::vector<Json>;
  using Member = std::pair<std::string, Json>;
  using Object = std::vector<Member>;

  Json() = default;  // null
  static Json boolean(bool b);
  static Json number(double x);
  static Json string(std::string s);
  static Json array(Array a);
  static Json object(Object o);

  Type type() const { return type_; }
  bool is_null() const { return type_ == Type::Null; }
  bool is_bool() const { return type_ == Type::Bool; }
  bool is_number() const { return type_ == Type::Number; }
  bool is_string() const { return type_ == Type::String; }
  bool is_array() const { return type_ == Type::Array; }
  bool is_object() const { return type_ == Type::Object; }
  // The value; std::invalid_argument if it is of another type.
  bool as_bool() const;
  double as_number() const;
  const std::string& as_string() const;
  const Array& as_array() const;
  const Object& as_object() const;
  // Member `key` of an object (nullptr when absent or when this is not an object).
  const Json* find(std::string_view key) const;
  // Member at a dotted path ("ss.c.A"), nullptr when a part is absent.
  const Json* find_path(std::string_view path) const;
  // "null", "a boolean", "a number", "a string", "an array", "an object"
  static const char* type_name(Type t);

 private:
  Type type_ = Type::Null;
  bool b_ = false;
  double x_ = 0.0;
  std::string s_;
  Array a_;
  Object o_;
};

// Parses one JSON document.  `source` names it in the error messages ("<source>:<line>:
// <column>: ...").
Json parse_json(std::string_view text, const std::string& source = "JSON");
// A document given as text (its first non-blank character is '{' or '[') or as the path
// of a file; the error names the file ("cannot read design file 'x.json': ...").
Json load_json(const std::string& text_or_path);
// How load_json names a document: the path, or "JSON text".
std::string json_source(const std::string& text_or_path);

// ---- filters -------------------------------------------------------------------------------

// A discrete SISO filter from a JSON object in the form the design document carries it:
//   {"A": [[..], ..], "B": [[b1], ..], "C": [[c1, ..]], "D": [[d]]}  (state space; the
//       realisation Python computed, e.g. "ss.q", "ss.pn_inv_q", "ss.c"), B and C also as
//       flat lists and D also as a number.
// A transfer function ({"num", "den"}, e.g. "q_z") is refused, naming the "ss" field that
// holds its realisation: C++ runs Python's realisation, it does not build one of its own.
// `field` names the value in the error messages.
DiscreteSS discrete_ss_from_json(const Json& filter, const std::string& field = "filter",
                                 const std::string& source = "JSON");
// The filter at the dotted path `field` of a design document (text or file path):
//   discrete_ss_from_json("q.json", "ss.q")     // flexjoint design qfilter ... --ts TS
//   discrete_ss_from_json("dob.json", "ss.q")   // flexjoint design dob ...
DiscreteSS discrete_ss_from_json(const std::string& text_or_path, const std::string& field);

// The sampling period "ts" of a design [s] (> 0).
double design_ts(const Json& design, const std::string& source = "JSON");
// Physics steps per controller tick for a design sampled every `ts` seconds on a simulator
// stepping `h`: ts / h, which must be an integer (to 1e-9 relative).
int design_period_steps(double ts, double h);

// ---- Kim & Chung's motor-side DOB --------------------------------------------------------

// One joint's motor-DOB design, as the MotorDOB block runs it:
//   tau_a = C0(z) (theta_n - theta) + c1 (dtheta_n - dtheta),
//   nominal motor B_n ddtheta_n + D_n dtheta_n = ...
// From the JSON of `flexjoint design dob --num 1 --den BN DN 0 --q kim:ORDER --tau T --ts TS`
// (B_n, D_n from "pn" = 1 / (B_n s^2 + D_n s)) or of `flexjoint design qfilter --q kim:ORDER
// --bn BN --dn DN --tau T --ts TS` (no "pn": B_n and D_n given in MotorDobOptions).
struct MotorDobDesign {
  double Bn = 0.0, Dn = 0.0;          // nominal inertia [kg m^2], damping [N m s/rad]
  double c1 = 0.0;                    // "c1" [N m s/rad]
  DiscreteSS C0;                      // "ss.c" [N m/rad]
  double ts = 0.0;                    // "ts" [s]: C0(z) is discretised for this period
  std::string q_spec;                 // "q_spec", e.g. "kim:3-2"
  double tau = 0.0;                   // "tau" [s]
  std::vector<std::string> warnings;  // "warnings" of the design command
};

struct MotorDobOptions {
  bool estimated_feedback = true;  // the paper's scheme (false: measured feedback)
  double passivity_eps = 0.0;      // eps of tau_k [rad/s]; 0 disables it
  // Nominal plant when the JSON has no "pn" (qfilter designs).  With a "pn" they must
  // agree with it (1e-9 relative) when given.
  std::optional<double> Bn, Dn;
};

MotorDobDesign motor_dob_design_from_json(const Json& design, const MotorDobOptions& opt = {},
                                          const std::string& source = "JSON");
MotorDobDesign motor_dob_design_from_json(const std::string& text_or_path,
                                          const MotorDobOptions& opt = {});
// A MotorDOB around `inner` with one design per joint (all with the same ts).
std::shared_ptr<MotorDOB> make_motor_dob(std::shared_ptr<Block> inner,
                                         const std::vector<MotorDobDesign>& joints,
                                         const MotorDobOptions& opt = {});
// A MotorDOB around `inner` with the same design on each of inner->n() joints.
std::shared_ptr<MotorDOB> motor_dob_from_json(std::shared_ptr<Block> inner,
                                              const std::string& text_or_path,
                                              const MotorDobOptions& opt = {});

// ---- Lee & Jung's classic DOB ------------------------------------------------------------

// From the JSON of `flexjoint design dob --num .. --den .. --q SPEC --tau T --ts TS`:
// "ss.q" and "ss.pn_inv_q" (Pn^-1 Q must be proper: "pn_inv_q_improper" false).
struct ClassicDobDesign {
  DiscreteSS q, pn_inv_q;
  double ts = 0.0;
  std::string q_spec;
  double tau = 0.0;
  std::vector<std::string> warnings;
};

ClassicDobDesign classic_dob_design_from_json(const Json& design,
                                              const std::string& source = "JSON");
ClassicDobDesign classic_dob_design_from_json(const std::string& text_or_path);
// A ClassicDOB around `outer` with the same design on each of outer->n() joints; y is
// the link angle q (measure_link) or the motor angle theta.
std::shared_ptr<ClassicDOB> classic_dob_from_json(std::shared_ptr<Block> outer,
                                                  const std::string& text_or_path,
                                                  bool measure_link = true);

}  // namespace flexjoint
