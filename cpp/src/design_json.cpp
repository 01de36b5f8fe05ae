// The reader of the design document (flexjoint.design.document, `flexjoint design ... --json`)
// and the controller factories built from it (see design_json.hpp).  The JSON text is
// parsed by Boost.JSON (its SAX parser, feeding flexjoint::Json values).
#include "flexjoint/design_json.hpp"

#include <boost/json/basic_parser_impl.hpp>
#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <new>
#include <sstream>
#include <stdexcept>

namespace flexjoint {

// ---- Json -------------------------------------------------------------------------------

Json Json::boolean(bool b) {
  Json j;
  j.type_ = Type::Bool;
  j.b_ = b;
  return j;
}
Json Json::number(double x) {
  Json j;
  j.type_ = Type::Number;
  j.x_ = x;
  return j;
}
Json Json::string(std::string s) {
  Json j;
  j.type_ = Type::String;
  j.s_ = std::move(s);
  return j;
}
Json Json::array(Array a) {
  Json j;
  j.type_ = Type::Array;
  j.a_ = std::move(a);
  return j;
}
Json Json::object(Object o) {
  Json j;
  j.type_ = Type::Object;
  j.o_ = std::move(o);
  return j;
}

const char* Json::type_name(Type t) {
  switch (t) {
    case Type::Null:
      return "null";
    case Type::Bool:
      return "a boolean";
    case Type::Number:
      return "a number";
    case Type::String:
      return "a string";
    case Type::Array:
      return "an array";
    case Type::Object:
      return "an object";
  }
  return "?";
}

namespace {

[[noreturn]] void wrong_type(Json::Type want, Json::Type got) {
  throw std::invalid_argument(std::string("JSON value: expected ") + Json::type_name(want) +
                              ", got " + Json::type_name(got));
}

}  // namespace

bool Json::as_bool() const {
  if (type_ != Type::Bool) wrong_type(Type::Bool, type_);
  return b_;
}
double Json::as_number() const {
  if (type_ != Type::Number) wrong_type(Type::Number, type_);
  return x_;
}
const std::string& Json::as_string() const {
  if (type_ != Type::String) wrong_type(Type::String, type_);
  return s_;
}
const Json::Array& Json::as_array() const {
  if (type_ != Type::Array) wrong_type(Type::Array, type_);
  return a_;
}
const Json::Object& Json::as_object() const {
  if (type_ != Type::Object) wrong_type(Type::Object, type_);
  return o_;
}

const Json* Json::find(std::string_view key) const {
  if (type_ != Type::Object) return nullptr;
  for (const auto& m : o_)
    if (m.first == key) return &m.second;
  return nullptr;
}

const Json* Json::find_path(std::string_view path) const {
  const Json* v = this;
  while (v) {
    const auto dot = path.find('.');
    v = v->find(path.substr(0, dot));
    if (dot == std::string_view::npos) return v;
    path.remove_prefix(dot + 1);
  }
  return nullptr;
}

// ---- parser: Boost.JSON's SAX parser builds the Json values -------------------------------

namespace {

// The basic_parser handler: every SAX event adds a value to the container on top of the
// stack.  Boost.JSON validates the text (RFC 8259: UTF-8, escapes, numbers; no comments,
// trailing commas, NaN or Infinity); the handler adds what it leaves to the caller:
// duplicate member names, the value count limit, doubles out of range.
class Builder {
 public:
  static constexpr std::size_t max_array_size = static_cast<std::size_t>(-1);
  static constexpr std::size_t max_object_size = static_cast<std::size_t>(-1);
  static constexpr std::size_t max_string_size = static_cast<std::size_t>(-1);
  static constexpr std::size_t max_key_size = static_cast<std::size_t>(-1);

  std::string error;  // a message of the handler's own (else Boost's error code)
  Json root;

  bool on_document_begin(boost::system::error_code&) { return true; }
  bool on_document_end(boost::system::error_code&) { return true; }

  bool on_array_begin(boost::system::error_code& ec) { return open(false, ec); }
  bool on_object_begin(boost::system::error_code& ec) { return open(true, ec); }
  bool on_array_end(std::size_t, boost::system::error_code& ec) { return close(ec); }
  bool on_object_end(std::size_t, boost::system::error_code& ec) { return close(ec); }

  bool on_string_part(boost::json::string_view s, std::size_t, boost::system::error_code&) {
    part_.append(s.data(), s.size());
    return true;
  }
  bool on_string(boost::json::string_view s, std::size_t, boost::system::error_code& ec) {
    part_.append(s.data(), s.size());
    std::string v;
    v.swap(part_);
    return add(Json::string(std::move(v)), ec);
  }
  bool on_key_part(boost::json::string_view s, std::size_t, boost::system::error_code&) {
    part_.append(s.data(), s.size());
    return true;
  }
  bool on_key(boost::json::string_view s, std::size_t, boost::system::error_code& ec) {
    part_.append(s.data(), s.size());
    Frame& f = stack_.back();
    for (const auto& m : f.object)
      if (m.first == part_) return fail("duplicate member name \"" + part_ + "\"", ec);
    f.key.swap(part_);
    part_.clear();
    return true;
  }
  bool on_number_part(boost::json::string_view, boost::system::error_code&) { return true; }
  bool on_int64(std::int64_t i, boost::json::string_view s, boost::system::error_code& ec) {
    // "-0" is an integer for Boost.JSON; as a double it keeps its sign (Python's -0.0)
    if (i == 0 && !s.empty() && s[0] == '-') return add(Json::number(-0.0), ec);
    return add(Json::number(static_cast<double>(i)), ec);
  }
  bool on_uint64(std::uint64_t u, boost::json::string_view, boost::system::error_code& ec) {
    return add(Json::number(static_cast<double>(u)), ec);
  }
  bool on_double(double d, boost::json::string_view, boost::system::error_code& ec) {
    if (!std::isfinite(d)) return fail("a number out of the range of a double", ec);
    return add(Json::number(d), ec);
  }
  bool on_bool(bool b, boost::system::error_code& ec) { return add(Json::boolean(b), ec); }
  bool on_null(boost::system::error_code& ec) { return add(Json(), ec); }
  bool on_comment_part(boost::json::string_view, boost::system::error_code&) { return true; }
  bool on_comment(boost::json::string_view, boost::system::error_code&) { return true; }

 private:
  struct Frame {
    bool is_object = false;
    Json::Array array;
    Json::Object object;
    std::string key;
  };
  std::vector<Frame> stack_;
  std::string part_;
  std::size_t values_ = 0;

  bool fail(std::string what, boost::system::error_code& ec) {
    error = std::move(what);
    ec = boost::json::error::exception;
    return false;
  }
  bool count(boost::system::error_code& ec) {
    if (++values_ > kMaxJsonValues)
      return fail("more than " + std::to_string(kMaxJsonValues) +
                      " values in the document (the design reader's limit)",
                  ec);
    return true;
  }
  bool open(bool is_object, boost::system::error_code& ec) {
    if (!count(ec)) return false;
    stack_.emplace_back();
    stack_.back().is_object = is_object;
    return true;
  }
  bool close(boost::system::error_code& ec) {
    Frame f = std::move(stack_.back());
    stack_.pop_back();
    Json v = f.is_object ? Json::object(std::move(f.object)) : Json::array(std::move(f.array));
    return place(std::move(v), ec);
  }
  bool add(Json v, boost::system::error_code& ec) {
    if (!count(ec)) return false;
    return place(std::move(v), ec);
  }
  bool place(Json v, boost::system::error_code&) {
    if (stack_.empty()) {
      root = std::move(v);
    } else if (stack_.back().is_object) {
      Frame& f = stack_.back();
      f.object.emplace_back(std::move(f.key), std::move(v));
      f.key.clear();
    } else {
      stack_.back().array.push_back(std::move(v));
    }
    return true;
  }
};

// "<source>:<line>:<column>: <what>" at byte `pos` of `text`.
[[noreturn]] void fail_at(std::string_view text, std::size_t pos, const std::string& source,
                          const std::string& what) {
  int line = 1, col = 1;
  for (std::size_t k = 0; k < pos && k < text.size(); ++k) {
    if (text[k] == '\n') {
      ++line;
      col = 1;
    } else {
      ++col;
    }
  }
  throw std::invalid_argument(source + ":" + std::to_string(line) + ":" + std::to_string(col) +
                              ": " + what);
}

// The byte at `pos`, for a message: 'x', or "byte 0x.." when it is not printable.
std::string got_at(std::string_view text, std::size_t pos) {
  if (pos >= text.size()) return "end of input";
  const unsigned char c = static_cast<unsigned char>(text[pos]);
  if (c >= 0x20 && c < 0x7f) return std::string("'") + static_cast<char>(c) + "'";
  char buf[16];
  std::snprintf(buf, sizeof buf, "byte 0x%02x", c);
  return buf;
}

// Boost.JSON's error code as a sentence of the reader's messages.
std::string syntax_message(const boost::system::error_code& ec, std::string_view text,
                           std::size_t pos) {
  namespace bj = boost::json;
  if (ec == bj::error::too_deep)
    return "arrays and objects nested deeper than " + std::to_string(kMaxJsonDepth) +
           " levels (the design reader's limit)";
  if (ec == bj::error::incomplete) return "incomplete JSON: the text ends inside a value";
  if (ec == bj::error::extra_data)
    return "expected end of input after the JSON value, got " + got_at(text, pos);
  if (ec == bj::error::exponent_overflow || ec == bj::error::number_too_large)
    return "a number out of the range of a double";
  std::string what = "invalid JSON (" + ec.message() + "), got " + got_at(text, pos);
  if (pos < text.size() && (text[pos] == 'N' || text[pos] == 'I'))
    what += " (NaN and Infinity are not JSON)";
  return what;
}

}  // namespace

Json parse_json(std::string_view text, const std::string& source) {
  if (text.size() > kMaxJsonBytes)
    fail_at(text, kMaxJsonBytes, source,
            "the document is longer than " + std::to_string(kMaxJsonBytes) +
                " bytes (the design reader's limit)");
  std::size_t first = 0;
  while (first < text.size() &&
         (text[first] == ' ' || text[first] == '\t' || text[first] == '\n' || text[first] == '\r'))
    ++first;
  if (first == text.size()) fail_at(text, first, source, "expected a JSON value, got end of input");
  boost::json::parse_options opt;
  opt.max_depth = static_cast<std::size_t>(kMaxJsonDepth);
  opt.numbers = boost::json::number_precision::precise;  // the nearest double, as Python's
  try {
    boost::json::basic_parser<Builder> p(opt);
    boost::system::error_code ec;
    const std::size_t n = p.write_some(false, text.data(), text.size(), ec);
    if (ec) {
      if (!p.handler().error.empty()) fail_at(text, n, source, p.handler().error);
      fail_at(text, n, source, syntax_message(ec, text, n));
    }
    std::size_t end = n;  // write_some stops after one complete value
    while (end < text.size() &&
           (text[end] == ' ' || text[end] == '\t' || text[end] == '\n' || text[end] == '\r'))
      ++end;
    if (end != text.size())
      fail_at(text, end, source,
              "expected end of input after the JSON value, got " + got_at(text, end));
    return std::move(p.handler().root);
  } catch (const std::bad_alloc&) {
    fail_at(text, 0, source, "out of memory reading the document");
  }
}

namespace {

bool looks_like_text(const std::string& s) {
  for (char c : s) {
    if (c == ' ' || c == '\t' || c == '\n' || c == '\r') continue;
    return c == '{' || c == '[';
  }
  return false;
}

}  // namespace

std::string json_source(const std::string& text_or_path) {
  return looks_like_text(text_or_path) ? std::string("JSON text") : text_or_path;
}

Json load_json(const std::string& text_or_path) {
  if (looks_like_text(text_or_path)) return parse_json(text_or_path, "JSON text");
  if (text_or_path.empty())
    throw std::invalid_argument("design: expected JSON text or the path of a JSON file, got ''");
  std::ifstream in(text_or_path, std::ios::binary);
  if (!in) {
    const int e = errno;
    throw std::invalid_argument("cannot read design file '" + text_or_path +
                                "': " + (e ? std::strerror(e) : "cannot open"));
  }
  // at most one byte past the limit is read: parse_json names a longer file's size limit
  std::string text(kMaxJsonBytes + 1, '\0');
  in.read(&text[0], static_cast<std::streamsize>(text.size()));
  if (in.bad()) throw std::invalid_argument("cannot read design file '" + text_or_path + "'");
  text.resize(static_cast<std::size_t>(in.gcount()));
  return parse_json(text, text_or_path);
}

// ---- fields of a design -------------------------------------------------------------------

namespace {

std::string fmt(double x) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.10g", x);
  return buf;
}

std::string describe(const Json& v) {
  switch (v.type()) {
    case Json::Type::Null:
      return "null";
    case Json::Type::Bool:
      return v.as_bool() ? "true" : "false";
    case Json::Type::Number:
      return "the number " + fmt(v.as_number());
    case Json::Type::String: {
      std::string s = v.as_string();
      if (s.size() > 40) s = s.substr(0, 37) + "...";
      return "the string \"" + s + "\"";
    }
    case Json::Type::Array:
      return "an array of " + std::to_string(v.as_array().size()) + " values";
    case Json::Type::Object:
      return "an object";
  }
  return "?";
}

// Field access on one design document; every error names the source and the field.
class Fields {
 public:
  Fields(const Json& root, std::string source) : root_(root), src_(std::move(source)) {
    if (!root.is_object())
      throw std::invalid_argument(src_ + ": expected a JSON object (the output of " +
                                  "flexjoint design ... --json), got " + describe(root));
    check_version();
  }
  const std::string& source() const { return src_; }

  [[noreturn]] void bad(const std::string& field, const std::string& expected,
                        const std::string& got) const {
    throw std::invalid_argument(src_ + ": field \"" + field + "\": expected " + expected +
                                ", got " + got);
  }
  [[noreturn]] void missing(const std::string& field, const std::string& expected) const {
    throw std::invalid_argument(src_ + ": field \"" + field + "\" is missing (expected " +
                                expected + ")");
  }
  const Json* find(const std::string& field) const { return root_.find_path(field); }
  const Json& get(const std::string& field, const std::string& expected) const {
    const Json* v = find(field);
    if (!v) missing(field, expected);
    return *v;
  }
  double number(const Json& v, const std::string& field, const std::string& expected) const {
    if (!v.is_number()) bad(field, expected, describe(v));
    return v.as_number();
  }
  double number(const std::string& field, const std::string& expected) const {
    return number(get(field, expected), field, expected);
  }
  std::vector<double> numbers(const Json& v, const std::string& field,
                              const std::string& expected) const {
    if (!v.is_array()) bad(field, expected, describe(v));
    std::vector<double> out;
    const auto& a = v.as_array();
    for (std::size_t k = 0; k < a.size(); ++k) {
      if (!a[k].is_number())
        bad(field, expected, describe(a[k]) + " at index " + std::to_string(k));
      out.push_back(a[k].as_number());
    }
    return out;
  }
  // A list of rows of numbers, all of one length.
  Eigen::MatrixXd matrix(const Json& v, const std::string& field,
                         const std::string& expected) const {
    if (!v.is_array()) bad(field, expected, describe(v));
    const auto& rows = v.as_array();
    std::vector<std::vector<double>> r;
    for (std::size_t k = 0; k < rows.size(); ++k) {
      if (!rows[k].is_array())
        bad(field, expected, "row " + std::to_string(k) + " " + describe(rows[k]));
      r.push_back(numbers(rows[k], field, expected));
      if (r.back().size() != r.front().size())
        bad(field, expected,
            "rows of " + std::to_string(r.front().size()) + " and " +
                std::to_string(r.back().size()) + " values");
    }
    const Eigen::Index m = static_cast<Eigen::Index>(r.size());
    const Eigen::Index n = m ? static_cast<Eigen::Index>(r[0].size()) : 0;
    Eigen::MatrixXd M(m, n);
    for (Eigen::Index i = 0; i < m; ++i)
      for (Eigen::Index j = 0; j < n; ++j) M(i, j) = r[i][j];
    return M;
  }
  std::string string_or(const std::string& field, const std::string& dflt) const {
    const Json* v = find(field);
    if (!v) return dflt;
    if (!v->is_string()) bad(field, "a string", describe(*v));
    return v->as_string();
  }
  // "schema" and "version" of a design document: version 2 (flexjoint.design.document),
  // or an object without them (version 1, the same layout before it had a version)
  void check_version() const {
    if (const Json* s = root_.find("schema"))
      if (!s->is_string() || s->as_string() != kDesignSchema)
        bad("schema", std::string("\"") + kDesignSchema + "\" (a flexjoint design document)",
            describe(*s));
    if (const Json* v = root_.find("version")) {
      if (!v->is_number() || !(v->as_number() == 1.0 || v->as_number() == kDesignVersion))
        bad("version",
            "1 or " + std::to_string(kDesignVersion) +
                " (this reader knows design documents up to version " +
                std::to_string(kDesignVersion) + "; a newer flexjoint wrote this one)",
            describe(*v));
    }
  }
  std::vector<std::string> warnings() const {
    std::vector<std::string> out;
    const Json* v = find("warnings");
    if (!v) return out;
    if (!v->is_array()) bad("warnings", "a list of strings", describe(*v));
    for (const auto& w : v->as_array()) {
      if (!w.is_string()) bad("warnings", "a list of strings", describe(w));
      out.push_back(w.as_string());
    }
    return out;
  }

 private:
  const Json& root_;
  std::string src_;
};

std::string dims(const Eigen::MatrixXd& M) {
  return std::to_string(M.rows()) + " x " + std::to_string(M.cols());
}

// A vector given as an n x 1 (column) or 1 x n (row) matrix or a flat list of n numbers.
Eigen::VectorXd ss_vector(const Fields& f, const Json& v, const std::string& field, Eigen::Index n,
                          bool column) {
  const std::string expected =
      column ? "a column of " + std::to_string(n) +
                   " numbers ([[b1], [b2], ...], one per "
                   "state of A)"
             : "a row of " + std::to_string(n) + " numbers ([[c1, c2, ...]], one per state of A)";
  if (!v.is_array()) f.bad(field, expected, describe(v));
  const auto& a = v.as_array();
  const bool flat = !a.empty() && a[0].is_number();
  Eigen::VectorXd out(n);
  if (flat || a.empty()) {
    const std::vector<double> x = f.numbers(v, field, expected);
    if (static_cast<Eigen::Index>(x.size()) != n)
      f.bad(field, expected, std::to_string(x.size()) + " numbers");
    for (Eigen::Index i = 0; i < n; ++i) out[i] = x[i];
    return out;
  }
  const Eigen::MatrixXd M = f.matrix(v, field, expected);
  if (column && M.rows() == n && M.cols() == 1) return M.col(0);
  if (!column && M.rows() == 1 && M.cols() == n) return M.row(0).transpose();
  if (n == 0 && M.size() == 0) return out;
  f.bad(field, expected, "a " + dims(M) + " matrix");
}

DiscreteSS ss_from_fields(const Fields& f, const Json& v, const std::string& field) {
  const std::string what = "a discrete filter: {\"A\", \"B\", \"C\", \"D\"} (state space)";
  if (!v.is_object()) f.bad(field, what, describe(v));
  if (const Json* Aj = v.find("A")) {
    const std::string fa = field + ".A";
    const std::string ea = "a square matrix (a list of rows of numbers; [] for a static gain)";
    const Eigen::MatrixXd Am = f.matrix(*Aj, fa, ea);
    if (Am.rows() != Am.cols()) f.bad(fa, ea, "a " + dims(Am) + " matrix");
    const Eigen::Index n = Am.rows();
    if (n > kMaxFilterOrder)
      f.bad(fa, "at most " + std::to_string(kMaxFilterOrder) + " states (the reader's limit)",
            "a " + dims(Am) + " matrix");
    for (const char* k : {"B", "C", "D"})
      if (!v.find(k))
        f.missing(field + "." + k, std::string("the ") + k + " of the state-space filter");
    const Eigen::VectorXd B = ss_vector(f, *v.find("B"), field + ".B", n, true);
    const Eigen::VectorXd C = ss_vector(f, *v.find("C"), field + ".C", n, false);
    const Json& Dj = *v.find("D");
    const std::string ed = "the direct feedthrough: a number or [[d]]";
    double D = 0.0;
    if (Dj.is_number()) {
      D = Dj.as_number();
    } else {
      const Eigen::MatrixXd Dm = f.matrix(Dj, field + ".D", ed);
      if (Dm.rows() != 1 || Dm.cols() != 1) f.bad(field + ".D", ed, "a " + dims(Dm) + " matrix");
      D = Dm(0, 0);
    }
    return DiscreteSS(Am, B, C.transpose(), D);
  }
  if (v.find("num") || v.find("den")) {
    // a transfer function: the document carries its realisation (Python's) in "ss"
    std::string where = "\"ss\"";
    for (const auto& [tf, ss] : {std::pair<const char*, const char*>{"q_z", "ss.q"},
                                 {"pn_inv_q_z", "ss.pn_inv_q"},
                                 {"c_z", "ss.c"}})
      if (field == tf) where = "\"" + std::string(ss) + "\"";
    f.bad(field,
          "a state-space filter {\"A\", \"B\", \"C\", \"D\"}: the design document carries "
          "the realisation of each discrete filter in " +
              where + " (C++ does not realise a transfer function)",
          "a transfer function {\"num\", \"den\"}");
  }
  f.missing(field + ".A", what);
}

double ts_of(const Fields& f) {
  const std::string e = "the sampling period [s] (> 0): design with --ts";
  const double ts = f.number("ts", e);
  if (!(ts > 0.0) || !std::isfinite(ts)) f.bad("ts", e, fmt(ts));
  return ts;
}

bool agree(double a, double b) { return std::fabs(a - b) <= 1e-9 * std::fmax(std::fabs(a), 1.0); }

}  // namespace

DiscreteSS discrete_ss_from_json(const Json& filter, const std::string& field,
                                 const std::string& source) {
  // the filter itself is the "document"; field names are relative to `field`
  Json wrapper = Json::object({{field, filter}});
  Fields f(wrapper, source);
  return ss_from_fields(f, *wrapper.find(field), field);
}

DiscreteSS discrete_ss_from_json(const std::string& text_or_path, const std::string& field) {
  const Json doc = load_json(text_or_path);
  Fields f(doc, json_source(text_or_path));
  return ss_from_fields(f, f.get(field, "a discrete filter ({\"A\", \"B\", \"C\", \"D\"})"), field);
}

double design_ts(const Json& design, const std::string& source) {
  return ts_of(Fields(design, source));
}

int design_period_steps(double ts, double h) {
  if (!(ts > 0.0) || !std::isfinite(ts))
    throw std::invalid_argument("design_period_steps: ts = " + fmt(ts) + ", expected > 0 [s]");
  if (!(h > 0.0) || !std::isfinite(h))
    throw std::invalid_argument("design_period_steps: h = " + fmt(h) + ", expected > 0 [s]");
  const double r = ts / h;
  const double k = std::round(r);
  if (k < 1.0 || std::fabs(r - k) > 1e-9 * r || k > 1e9)
    throw std::invalid_argument("design_period_steps: the design's ts = " + fmt(ts) +
                                " s is not an integer multiple of the physics step h = " + fmt(h) +
                                " s (ts / h = " + fmt(r) + ")");
  return static_cast<int>(k);
}

// ---- motor-side DOB -----------------------------------------------------------------------

MotorDobDesign motor_dob_design_from_json(const Json& design, const MotorDobOptions& opt,
                                          const std::string& source) {
  const Fields f(design, source);
  MotorDobDesign d;
  const std::string kim =
      "of a Kim & Chung design: flexjoint design dob|qfilter --q kim:ORDER --ts TS --json";
  d.c1 = f.number("c1", "a number, the gain on the velocity error [N m s/rad] " + kim);
  d.C0 = ss_from_fields(f, f.get("ss.c", "C0(z) as a state-space filter " + kim), "ss.c");
  d.ts = ts_of(f);
  d.q_spec = f.string_or("q_spec", "");
  if (const Json* t = f.find("tau")) d.tau = f.number(*t, "tau", "a number [s]");
  d.warnings = f.warnings();

  if (const Json* pn = f.find("pn")) {
    const std::string e =
        "the nominal motor 1 / (B_n s^2 + D_n s): {\"num\": [b], \"den\": [a2, a1, 0]}";
    if (!pn->is_object()) f.bad("pn", e, describe(*pn));
    const std::vector<double> num = f.numbers(f.get("pn.num", e), "pn.num", e);
    const std::vector<double> den = f.numbers(f.get("pn.den", e), "pn.den", e);
    if (num.size() != 1 || !(num[0] != 0.0))
      f.bad("pn.num", e, std::to_string(num.size()) + " coefficients");
    if (den.size() != 3 || den[2] != 0.0)
      f.bad("pn.den", e,
            den.size() == 3 ? "a constant term " + fmt(den[2])
                            : std::to_string(den.size()) + " coefficients");
    d.Bn = den[0] / num[0];
    d.Dn = den[1] / num[0];
    if (!(d.Bn > 0.0)) f.bad("pn", "a positive B_n", "B_n = " + fmt(d.Bn));
    if (!(d.Dn >= 0.0)) f.bad("pn", "a non-negative D_n", "D_n = " + fmt(d.Dn));
    if (opt.Bn && !agree(*opt.Bn, d.Bn))
      f.bad("pn", "B_n = MotorDobOptions::Bn = " + fmt(*opt.Bn), "B_n = " + fmt(d.Bn));
    if (opt.Dn && !agree(*opt.Dn, d.Dn))
      f.bad("pn", "D_n = MotorDobOptions::Dn = " + fmt(*opt.Dn), "D_n = " + fmt(d.Dn));
  } else {
    if (!opt.Bn || !opt.Dn)
      f.missing("pn",
                "the nominal motor 1 / (B_n s^2 + D_n s) of flexjoint design dob; for a "
                "flexjoint design qfilter design give MotorDobOptions::Bn and ::Dn, the "
                "--bn and --dn it was designed with");
    d.Bn = *opt.Bn;
    d.Dn = *opt.Dn;
    if (!(d.Bn > 0.0))
      throw std::invalid_argument(source + ": MotorDobOptions::Bn = " + fmt(d.Bn) +
                                  ", expected > 0 [kg m^2]");
    if (!(d.Dn >= 0.0))
      throw std::invalid_argument(source + ": MotorDobOptions::Dn = " + fmt(d.Dn) +
                                  ", expected >= 0 [N m s/rad]");
  }
  return d;
}

MotorDobDesign motor_dob_design_from_json(const std::string& text_or_path,
                                          const MotorDobOptions& opt) {
  return motor_dob_design_from_json(load_json(text_or_path), opt, json_source(text_or_path));
}

std::shared_ptr<MotorDOB> make_motor_dob(std::shared_ptr<Block> inner,
                                         const std::vector<MotorDobDesign>& joints,
                                         const MotorDobOptions& opt) {
  if (!inner) throw std::invalid_argument("make_motor_dob: inner: expected a block, got null");
  const int n = static_cast<int>(joints.size());
  if (n != inner->n())
    throw std::invalid_argument("make_motor_dob: " + std::to_string(n) +
                                " designs, expected one per joint of the inner block (" +
                                std::to_string(inner->n()) + ")");
  Vec Bn(n), Dn(n), c1(n);
  std::vector<DiscreteSS> C0;
  for (int i = 0; i < n; ++i) {
    const MotorDobDesign& d = joints[static_cast<std::size_t>(i)];
    if (!agree(d.ts, joints[0].ts))
      throw std::invalid_argument("make_motor_dob: joint " + std::to_string(i) +
                                  "'s design has ts = " + fmt(d.ts) + " s, joint 0's " +
                                  fmt(joints[0].ts) + " s (expected one period)");
    Bn[i] = d.Bn;
    Dn[i] = d.Dn;
    c1[i] = d.c1;
    C0.push_back(d.C0);
  }
  if (!(opt.passivity_eps >= 0.0))
    throw std::invalid_argument("make_motor_dob: passivity_eps = " + fmt(opt.passivity_eps) +
                                ", expected >= 0 [rad/s]");
  return std::make_shared<MotorDOB>(std::move(inner), Bn, Dn, std::move(C0), c1,
                                    opt.estimated_feedback, Vec::Constant(n, opt.passivity_eps));
}

std::shared_ptr<MotorDOB> motor_dob_from_json(std::shared_ptr<Block> inner,
                                              const std::string& text_or_path,
                                              const MotorDobOptions& opt) {
  if (!inner) throw std::invalid_argument("motor_dob_from_json: inner: expected a block, got null");
  const MotorDobDesign d = motor_dob_design_from_json(text_or_path, opt);
  const std::size_t n = static_cast<std::size_t>(inner->n());
  return make_motor_dob(std::move(inner), std::vector<MotorDobDesign>(n, d), opt);
}

// ---- classic DOB ----------------------------------------------------------------------------

ClassicDobDesign classic_dob_design_from_json(const Json& design, const std::string& source) {
  const Fields f(design, source);
  if (const Json* imp = f.find("pn_inv_q_improper")) {
    if (!imp->is_bool()) f.bad("pn_inv_q_improper", "true or false", describe(*imp));
    if (imp->as_bool())
      f.bad("pn_inv_q_improper",
            "false: the classic DOB runs a proper Pn^-1 Q(z) (a Kim & Chung design runs "
            "C(z) in the motor-side DOB: motor_dob_from_json)",
            "true");
  }
  const std::string of = " of flexjoint design dob ... --ts TS --json";
  ClassicDobDesign d;
  d.q = ss_from_fields(f, f.get("ss.q", "Q(z) as a state-space filter" + of), "ss.q");
  d.pn_inv_q = ss_from_fields(f, f.get("ss.pn_inv_q", "Pn^-1 Q(z) as a state-space filter" + of),
                              "ss.pn_inv_q");
  d.ts = ts_of(f);
  d.q_spec = f.string_or("q_spec", "");
  if (const Json* t = f.find("tau")) d.tau = f.number(*t, "tau", "a number [s]");
  d.warnings = f.warnings();
  return d;
}

ClassicDobDesign classic_dob_design_from_json(const std::string& text_or_path) {
  return classic_dob_design_from_json(load_json(text_or_path), json_source(text_or_path));
}

std::shared_ptr<ClassicDOB> classic_dob_from_json(std::shared_ptr<Block> outer,
                                                  const std::string& text_or_path,
                                                  bool measure_link) {
  if (!outer)
    throw std::invalid_argument("classic_dob_from_json: outer: expected a block, got null");
  const ClassicDobDesign d = classic_dob_design_from_json(text_or_path);
  const std::size_t n = static_cast<std::size_t>(outer->n());
  return std::make_shared<ClassicDOB>(std::move(outer), std::vector<DiscreteSS>(n, d.pn_inv_q),
                                      std::vector<DiscreteSS>(n, d.q), measure_link);
}

}  // namespace flexjoint
