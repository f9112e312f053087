// Host-side tests of the SocketCAN layer: kernel frame conversion, filters, error-frame decoding
// and setup errors. Everything that needs a real CAN stack runs in the VM (tests/vm).
#include <catch2/catch.hpp>

#include <linux/can/error.h>

#include <cerrno>
#include <cstring>
#include <random>

#include "can/socketcan.hpp"

using namespace dl::can;

namespace {

CanFrame make(std::uint32_t id, std::uint8_t flags, std::uint8_t len, std::uint8_t first = 0x10) {
  CanFrame f;
  f.id = id;
  f.flags = flags;
  f.len = len;
  if ((flags & flag_remote) == 0) {
    for (std::size_t i = 0; i < len; ++i) f.data[i] = static_cast<std::uint8_t>(first + i);
  }
  return f;
}

CanFrame round_trip(const CanFrame& in) {
  canfd_frame raw{};
  const std::size_t size = to_kernel(in, raw);
  REQUIRE(size != 0);
  CanFrame out;
  REQUIRE(from_kernel(&raw, size, out));
  return out;
}

// The kernel's filter rule (net/can/af_can.c): a frame passes a filter when
// (can_id & mask) == (filter_id & mask); error frames never go through these filters.
bool kernel_accepts(const std::vector<can_filter>& filters, canid_t can_id) {
  if (filters.empty()) return true;
  for (const can_filter& f : filters) {
    if ((can_id & f.can_mask) == (f.can_id & f.can_mask)) return true;
  }
  return false;
}

}  // namespace

TEST_CASE("classic frames convert to the kernel layout and back", "[socketcan]") {
  const CanFrame std_frame = make(0x123, 0, 4);
  canfd_frame raw{};
  REQUIRE(to_kernel(std_frame, raw) == CAN_MTU);
  can_frame cf{};
  std::memcpy(&cf, &raw, sizeof cf);
  CHECK(cf.can_id == 0x123U);
  CHECK(cf.len == 4);
  CHECK(cf.data[0] == 0x10);
  CHECK(cf.data[3] == 0x13);
  CHECK(round_trip(std_frame) == std_frame);

  const CanFrame ext = make(0x1ABCDEF0, flag_extended, 8);
  REQUIRE(to_kernel(ext, raw) == CAN_MTU);
  std::memcpy(&cf, &raw, sizeof cf);
  CHECK(cf.can_id == (0x1ABCDEF0U | CAN_EFF_FLAG));
  CHECK(round_trip(ext) == ext);

  // An extended frame with a small id stays extended (00000123 is not 123).
  const CanFrame small_ext = make(0x123, flag_extended, 1);
  CHECK(round_trip(small_ext).is_extended());
  CHECK(round_trip(small_ext) == small_ext);

  for (std::uint8_t len = 0; len <= 8; ++len) {
    const CanFrame f = make(0x7FF, 0, len);
    CHECK(round_trip(f) == f);
  }
}

TEST_CASE("remote frames keep their requested length and carry no data", "[socketcan]") {
  CanFrame rtr = make(0x321, flag_remote, 5);
  canfd_frame raw{};
  REQUIRE(to_kernel(rtr, raw) == CAN_MTU);
  can_frame cf{};
  std::memcpy(&cf, &raw, sizeof cf);
  CHECK(cf.can_id == (0x321U | CAN_RTR_FLAG));
  CHECK(cf.len == 5);
  // Garbage in the kernel's data bytes of a remote frame must not leak into the CanFrame.
  cf.data[0] = 0xAA;
  CanFrame out;
  REQUIRE(from_kernel(&cf, CAN_MTU, out));
  CHECK(out == rtr);
  CHECK(out.data[0] == 0);
}

TEST_CASE("the raw DLC 9..15 of an 8-byte classic frame survives", "[socketcan]") {
  for (std::uint8_t dlc = 9; dlc <= 15; ++dlc) {
    CanFrame f = make(0x100, 0, 8);
    f.len8_dlc = dlc;
    canfd_frame raw{};
    REQUIRE(to_kernel(f, raw) == CAN_MTU);
    can_frame cf{};
    std::memcpy(&cf, &raw, sizeof cf);
    CHECK(cf.len8_dlc == dlc);
    CHECK(round_trip(f) == f);
  }
  // From the kernel: a len8_dlc on a frame that is not 8 bytes long is not a raw DLC.
  can_frame cf{};
  cf.can_id = 0x100;
  cf.len = 3;
  cf.len8_dlc = 12;
  CanFrame out;
  REQUIRE(from_kernel(&cf, CAN_MTU, out));
  CHECK(out.len8_dlc == 0);
}

TEST_CASE("CAN FD frames of every length and flag combination round-trip", "[socketcan]") {
  for (std::uint8_t dlc = 0; dlc < 16; ++dlc) {
    for (std::uint8_t extra : {std::uint8_t{0}, std::uint8_t{flag_brs}, std::uint8_t{flag_esi},
                               std::uint8_t{flag_brs | flag_esi}, std::uint8_t{flag_fdf | flag_brs}}) {
      const std::uint8_t len = fd_dlc_to_len(dlc);
      for (bool ext : {false, true}) {
        const CanFrame f = make(ext ? 0x18DAF110U : 0x7E0U,
                                static_cast<std::uint8_t>(flag_fd | extra | (ext ? flag_extended : 0)), len, 0x80);
        canfd_frame raw{};
        REQUIRE(to_kernel(f, raw) == CANFD_MTU);
        CHECK(raw.len == len);
        CHECK(((raw.flags & CANFD_FDF) != 0) == ((extra & flag_fdf) != 0));
        CHECK(((raw.flags & CANFD_BRS) != 0) == ((extra & flag_brs) != 0));
        CHECK(((raw.flags & CANFD_ESI) != 0) == ((extra & flag_esi) != 0));
        CHECK(round_trip(f) == f);
      }
    }
  }
}

TEST_CASE("the frame kind comes from the byte count read", "[socketcan]") {
  canfd_frame raw{};
  raw.can_id = 0x55;
  raw.len = 8;
  CanFrame out;
  REQUIRE(from_kernel(&raw, CANFD_MTU, out));
  CHECK(out.is_fd());
  REQUIRE(from_kernel(&raw, CAN_MTU, out));
  CHECK_FALSE(out.is_fd());
  for (std::size_t bad : {std::size_t{0}, std::size_t{8}, CAN_MTU - 1, CAN_MTU + 1, CANFD_MTU - 1, CANFD_MTU + 1}) {
    CHECK_FALSE(from_kernel(&raw, bad, out));
  }
  // A length byte beyond the frame kind's maximum is clamped, never read past the buffer.
  raw.len = 200;
  REQUIRE(from_kernel(&raw, CANFD_MTU, out));
  CHECK(out.len == 64);
  REQUIRE(from_kernel(&raw, CAN_MTU, out));
  CHECK(out.len == 8);
}

TEST_CASE("frames that cannot be sent are refused with a reason", "[socketcan]") {
  CHECK(validate_for_send(make(0x7FF, 0, 8), false) == nullptr);
  CHECK(validate_for_send(make(0x800, 0, 8), false) != nullptr);
  CHECK(validate_for_send(make(0x1FFFFFFF, flag_extended, 8), false) == nullptr);
  CHECK(validate_for_send(make(0x20000000, flag_extended, 8), false) != nullptr);
  CHECK(validate_for_send(make(0x100, 0, 9), false) != nullptr);
  CHECK(validate_for_send(make(0x100, flag_fd, 12), false) != nullptr);  // socket without FD
  CHECK(validate_for_send(make(0x100, flag_fd, 12), true) == nullptr);
  CHECK(validate_for_send(make(0x100, flag_fd, 13), true) != nullptr);
  CHECK(validate_for_send(make(0x100, flag_fd | flag_remote, 8), true) != nullptr);
  CHECK(validate_for_send(make(0x100, flag_brs, 8), true) != nullptr);
  CHECK(validate_for_send(make(0x100, flag_fdf, 8), true) != nullptr);
  CanFrame bad_dlc = make(0x100, 0, 7);
  bad_dlc.len8_dlc = 10;
  CHECK(validate_for_send(bad_dlc, false) != nullptr);
  canfd_frame raw{};
  CHECK(to_kernel(make(0x800, 0, 1), raw) == 0);
}

TEST_CASE("error frames convert with their class bits and decode into fields", "[socketcan]") {
  // As a CAN driver reports "controller reached rx warning level, error counters tx=3 rx=97".
  can_frame cf{};
  cf.can_id = CAN_ERR_FLAG | CAN_ERR_CRTL | CAN_ERR_CNT;
  cf.len = CAN_ERR_DLC;
  cf.data[1] = CAN_ERR_CRTL_RX_WARNING;
  cf.data[6] = 3;
  cf.data[7] = 97;
  CanFrame out;
  REQUIRE(from_kernel(&cf, CAN_MTU, out));
  CHECK(out.is_error());
  CHECK_FALSE(out.is_extended());
  CHECK(out.id == (CAN_ERR_CRTL | CAN_ERR_CNT));
  const CanErrorInfo info = decode_error_frame(out);
  CHECK(info.classes == (CAN_ERR_CRTL | CAN_ERR_CNT));
  CHECK(info.controller == CAN_ERR_CRTL_RX_WARNING);
  CHECK(info.counters_valid);
  CHECK(info.tx_errors == 3);
  CHECK(info.rx_errors == 97);
  CHECK(info.state == ControllerState::warning);
  CHECK(describe(info) == "controller(rx-warning) counters tx=3 rx=97");
  CHECK(round_trip(out) == out);

  CanFrame busoff = make(CAN_ERR_BUSOFF | CAN_ERR_PROT, flag_error, 8, 0);
  busoff.data = {};
  busoff.data[2] = CAN_ERR_PROT_STUFF;
  busoff.data[3] = CAN_ERR_PROT_LOC_DATA;
  const CanErrorInfo b = decode_error_frame(busoff);
  CHECK(b.state == ControllerState::bus_off);
  CHECK(b.protocol_type == CAN_ERR_PROT_STUFF);
  CHECK(describe(b) == "protocol(stuff)@data bus-off");
  CHECK(decode_error_frame(make(0x100, 0, 8)).classes == 0);  // not an error frame
}

TEST_CASE("receive filters keep standard and extended ids apart and pass only wanted ids", "[socketcan]") {
  const std::vector<CanId> wanted{{0x100, false}, {0x100, true}, {0x7FF, false}, {0x18FEF100, true}, {0x100, false}};
  const std::vector<can_filter> filters = build_filters(wanted);
  CHECK(filters.size() == 4);  // the duplicate 0x100 std is merged
  CHECK(build_filters({}).empty());

  // Property: against the kernel's rule, exactly the wanted (id, kind) pairs pass, remote
  // requests for them too, and their neighbours do not.
  std::mt19937 rng(7);
  std::uniform_int_distribution<std::uint32_t> any_ext(0, 0x1FFFFFFF);
  std::vector<std::pair<std::uint32_t, bool>> probes{{0x100, false},     {0x100, true},     {0x101, false},
                                                     {0x0FF, true},      {0x7FF, false},    {0x7FF, true},
                                                     {0x18FEF100, true}, {0x18FEF101, true}};
  for (int i = 0; i < 2000; ++i)
    probes.emplace_back(any_ext(rng) & 0x7FF, false), probes.emplace_back(any_ext(rng), true);
  for (const auto& [id, ext] : probes) {
    const bool want = std::find(wanted.begin(), wanted.end(), CanId{id, ext}) != wanted.end();
    const canid_t can_id = id | (ext ? CAN_EFF_FLAG : 0U);
    INFO("id " << std::hex << id << (ext ? " ext" : " std"));
    CHECK(kernel_accepts(filters, can_id) == want);
    CHECK(kernel_accepts(filters, can_id | CAN_RTR_FLAG) == want);
  }
}

TEST_CASE("setup failures name the interface, the step and the errno text", "[socketcan]") {
  SocketCanOptions options;
  options.interface = "dlnosuch0";
  try {
    SocketCan socket(options);
    FAIL("opening a CAN socket on a missing interface succeeded");
  } catch (const SocketCanError& e) {
    const std::string what = e.what();
    INFO(what);
    CHECK(what.find("dlnosuch0") != std::string::npos);
    CHECK(e.error_code() != 0);
    CHECK(what.find(std::strerror(e.error_code())) != std::string::npos);
    // Either this host has no AF_CAN (socket fails) or it has and the interface is missing.
    CHECK((e.error_code() == EAFNOSUPPORT || e.error_code() == ENODEV));
  }
  options.interface = "an-interface-name-too-long";
  CHECK_THROWS_WITH(SocketCan(options),
                    Catch::Contains("an-interface-name-too-long") && Catch::Contains("interface name"));
  options.interface.clear();
  CHECK_THROWS_AS(SocketCan(options), SocketCanError);
  options.interface = "vcan0";
  options.batch = 0;
  CHECK_THROWS_WITH(SocketCan(options), Catch::Contains("batch"));
}

TEST_CASE("send retries ENOBUFS a bounded number of times, counted, then drops", "[socketcan]") {
  // A fake send that fails with the given errnos, then succeeds.
  auto run = [](std::vector<int> errors, int retries, SocketCanCounters& counters, int& waits) {
    std::size_t call = 0;
    auto attempt = [&]() { return call < errors.size() ? errors[call++] : (++call, 0); };
    auto wait = [&](int) { ++waits; };
    const IoResult r = send_with_retry(attempt, wait, retries, counters);
    return std::pair{r, call};
  };
  SocketCanCounters c;
  int waits = 0;
  auto [ok, calls] = run({ENOBUFS, ENOBUFS}, 3, c, waits);
  CHECK(ok.status == IoStatus::ok);
  CHECK(calls == 3);
  CHECK(c.frames_sent == 1);
  CHECK(c.send_retries == 2);
  CHECK(waits == 2);
  CHECK(c.send_dropped == 0);

  SocketCanCounters d;
  waits = 0;
  auto [full, full_calls] = run({ENOBUFS, EAGAIN, ENOBUFS, ENOBUFS, ENOBUFS}, 3, d, waits);
  CHECK(full.status == IoStatus::buffer_full);
  CHECK(full_calls == 4);  // the first try and 3 retries, never more
  CHECK(d.send_retries == 3);
  CHECK(d.send_dropped == 1);
  CHECK(d.frames_sent == 0);

  SocketCanCounters e;
  auto [down, down_calls] = run({ENOBUFS, ENETDOWN}, 3, e, waits);
  CHECK(down.status == IoStatus::link_down);
  CHECK(down.error == ENETDOWN);
  CHECK(down_calls == 2);
  CHECK(e.send_errors == 1);
  CHECK(run({ENODEV}, 3, e, waits).first.status == IoStatus::no_device);
  CHECK(run({EINVAL}, 3, e, waits).first.status == IoStatus::error);

  SocketCanCounters z;
  auto [none, none_calls] = run({ENOBUFS}, 0, z, waits);
  CHECK(none.status == IoStatus::buffer_full);
  CHECK(none_calls == 1);
}
