// libFuzzer target of the design reader (design_json.hpp): any byte string is parsed as a
// design document and handed to every factory.  The reader's promise: each input gives a
// value or a std::invalid_argument; anything else (a crash, an ASan/UBSan report, another
// exception such as std::bad_alloc, a leak) fails the run.
#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <string_view>

#include "flexjoint/basic_blocks.hpp"
#include "flexjoint/design_json.hpp"

using namespace flexjoint;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  Json doc;
  try {
    doc = parse_json(text, "fuzz.json");
  } catch (const std::invalid_argument&) {
    return 0;
  }
  // every factory of a design, on the parsed document; each one may refuse it
  const auto attempt = [](auto f) {
    try {
      f();
    } catch (const std::invalid_argument&) {
    }
  };
  attempt([&] { design_ts(doc, "fuzz.json"); });
  for (const char* field : {"ss.q", "ss.c", "q_z", "c_z", "q_z_ss", "ss.pn_inv_q"})
    attempt([&] {
      if (const Json* f = doc.find_path(field)) {
        DiscreteSS ss = discrete_ss_from_json(*f, field, "fuzz.json");
        ss.reset();
        ss.step(1.0);
      }
    });
  attempt([&] {
    MotorDobOptions opt;
    opt.Bn = 2.3;
    opt.Dn = 0.01;
    const MotorDobDesign d = motor_dob_design_from_json(doc, opt, "fuzz.json");
    auto dob = make_motor_dob(std::make_shared<OpenLoop>(1), {d}, opt);
    Bus bus;
    bus.resize(1);
    dob->configure(d.ts);
    dob->connect(channel::all);
    dob->reset(bus);
    dob->step(bus);
  });
  attempt([&] { classic_dob_design_from_json(doc, "fuzz.json"); });
  return 0;
}
