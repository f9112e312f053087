// The pipeline's warnings channel (issue 12): frame notices name the frame concerned by its push
// ordinal, once per bad message; run_warnings turns the counts into sentences naming the channel,
// the message and the consequence; fallback_warnings lists what an unbound channel changes.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cstdint>
#include <string>
#include <vector>

#include "pipeline/pipeline_warnings.hpp"
#include "pipeline_helpers.hpp"

using namespace pipeline_test;
using dl::pipeline::FrameNotice;
using dl::pipeline::NoticeKind;
using dl::pipeline::Pipeline;
using dl::pipeline::Warning;
using dl::pipeline::WarningKind;

namespace {

const Recording& run() {
  static const Recording r = record(R"(name: g3
duration_s: 6
gear: 3
seed: 5
procedure: {centre_speed_kph: 56, band_kph: 6, tip_in_pedal: 0.35, stab_pedal: 0.5, stab_s: 0.5}
)");
  return r;
}

std::uint32_t id_of(const std::string& message) { return analyzer().dbc.find_message(message)->id; }

std::vector<Warning> of_kind(const std::vector<Warning>& all, WarningKind kind) {
  std::vector<Warning> out;
  std::copy_if(all.begin(), all.end(), std::back_inserter(out), [&](const Warning& w) { return w.kind == kind; });
  return out;
}

bool contains(const std::string& text, const std::string& token) { return text.find(token) != std::string::npos; }

}  // namespace

TEST_CASE("a clean recording gives no notice and no warning") {
  const Warned fed = warned(run().frames, analyzer().pipeline, [](dl::can::CanFrame&) { return true; });
  CHECK(fed.notices.empty());
  for (const auto& w : fed.warnings) INFO(w.text);
  CHECK(fed.warnings.empty());
}

TEST_CASE("a short bound message: one notice at its first frame, one warning with the counts") {
  const std::uint32_t speeds = id_of("TCM_ShaftSpeeds");
  std::uint64_t ordinal = 0;
  std::uint64_t first = 0;
  std::uint64_t shortened = 0;
  const Warned fed = warned(run().frames, analyzer().pipeline, [&](dl::can::CanFrame& f) {
    ++ordinal;
    if (f.id == speeds) {
      f.len = 3;  // TransInputSpeed (bytes 0-1) still fits, TransOutputSpeed (2-3) does not
      if (first == 0) first = ordinal;
      ++shortened;
    }
    return true;
  });
  REQUIRE(fed.notices.size() == 1);
  CHECK(fed.notices[0].kind == NoticeKind::dlc_mismatch);
  CHECK(fed.notices[0].frame == first);
  CHECK(fed.notices[0].len == 3);
  CHECK(fed.notices[0].missing == 1);
  const auto dlc = of_kind(fed.warnings, WarningKind::dlc_mismatch);
  REQUIRE(dlc.size() == 1);
  CHECK(dlc[0].frame == first);
  const std::string counts = std::to_string(shortened) + " of " + std::to_string(shortened) + " frames";
  CHECK(contains(dlc[0].text, "message TCM_ShaftSpeeds (0x0D0): " + counts));
  CHECK(contains(dlc[0].text, "the DBC's 8 bytes"));
  // The signal that never fitted is a channel never seen, with the reason.
  const auto never = of_kind(fed.warnings, WarningKind::channel_never_seen);
  REQUIRE(never.size() == 1);
  CHECK(contains(never[0].text, "channels.toss_rpm (TCM_ShaftSpeeds.TransOutputSpeed, id 0x0D0)"));
  CHECK(contains(never[0].text, "none carried the signal"));
}

TEST_CASE("a bound channel absent from the input is named with its consequence, all absent is one warning") {
  const std::uint32_t pedal = id_of("ECM_Pedal");
  const Warned no_pedal =
      warned(run().frames, analyzer().pipeline, [&](const dl::can::CanFrame& f) { return f.id != pedal; });
  const auto never = of_kind(no_pedal.warnings, WarningKind::channel_never_seen);
  REQUIRE(never.size() == 1);
  CHECK(contains(never[0].text, "channels.pedal_pct (ECM_Pedal.AccelPedalPosition, id 0x150) never had a sample"));
  CHECK(contains(never[0].text, "no tip-in or tip-out can be triggered"));

  // Every id moved off the DBC: no bound channel at all, and the unknown ids with a sample.
  const Warned none = warned(run().frames, analyzer().pipeline, [](dl::can::CanFrame& f) {
    f.id = 0x7F0 + (f.id & 0x7);
    return true;
  });
  CHECK(of_kind(none.warnings, WarningKind::channel_never_seen).empty());
  REQUIRE(of_kind(none.warnings, WarningKind::no_bound_channel).size() == 1);
  const auto unknown = of_kind(none.warnings, WarningKind::unknown_ids);
  REQUIRE(unknown.size() == 1);
  CHECK(contains(unknown[0].text, "(100.0 %) have ids the DBC does not know (first: 0x7F"));
}

TEST_CASE("a gear channel stuck at 0 is a warning, the gear was inferred from the speeds") {
  const std::uint32_t status = id_of("TCM_Status");
  const Warned fed = warned(run().frames, analyzer().pipeline, [&](dl::can::CanFrame& f) {
    if (f.id == status) f.data[0] &= 0xF0;  // GearEngaged: bits 0-3
    return true;
  });
  const auto gear = of_kind(fed.warnings, WarningKind::gear_never_reported);
  REQUIRE(gear.size() == 1);
  CHECK(contains(gear[0].text, "channels.gear (TCM_Status.GearEngaged, id 0x0D4) never reported a driving gear"));
  CHECK(contains(gear[0].text, "inferred from TIS/TOS"));
}

TEST_CASE("fallbacks: each unbound channel that changes a method is named, a full binding has none") {
  const dl::can::Codec codec(analyzer().dbc);
  {
    const Pipeline full(codec, analyzer().pipeline);
    CHECK(dl::pipeline::fallback_warnings(full).empty());
  }
  auto config = analyzer().pipeline;
  config.channels[dl::dsp::index(dl::dsp::Channel::pedal_pct)].reset();
  config.channels[dl::dsp::index(dl::dsp::Channel::seat_accel_x_g)].reset();
  const Pipeline reduced(codec, config);
  const auto f = dl::pipeline::fallback_warnings(reduced);
  REQUIRE(f.size() == 2);
  CHECK(
      contains(f[0].text, "channels.pedal_pct is not bound: tip-ins and tip-outs are triggered on the engine torque"));
  CHECK(contains(f[1].text, "channels.seat_accel_x_g is not bound: VDV and TWVDV are computed from TOSSd"));
}
