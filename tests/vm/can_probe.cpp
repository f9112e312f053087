// can_probe — the in-VM side of the SocketCAN tests (tests/vm/*.sh run it next to can-utils).
//
// Each sub-command exercises dl::can::SocketCan / CanLink / SocketCanReader on a real kernel CAN
// stack and checks what it saw. Every check prints "FAIL: <what>" when it fails and the process
// exits 1; a run with no failure prints "PASS <sub-command>" and exits 0. Counts and rates are
// printed as "key=value" so the host log shows them.
#include <CLI/CLI.hpp>

#include <linux/can/error.h>

#include <chrono>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iostream>
#include <string>
#include <thread>
#include <vector>

#include "can/candump.hpp"
#include "can/socketcan.hpp"
#include "daemon/frame_ring.hpp"
#include "daemon/socketcan_reader.hpp"
#include "rt/doorbell.hpp"

using namespace dl::can;
using dl::daemon::ReaderStats;
using dl::daemon::SocketCanReader;
using Clock = std::chrono::steady_clock;

namespace {

int failures = 0;

void check(bool ok, const std::string& what) {
  if (!ok) {
    ++failures;
    std::printf("FAIL: %s\n", what.c_str());
  }
}

int finish(const char* name) {
  std::fflush(stdout);
  if (failures == 0) std::printf("PASS %s\n", name);
  return failures == 0 ? 0 : 1;
}

void touch(const std::string& path) {
  if (!path.empty()) std::ofstream(path) << "ready\n";
}

bool exists(const std::string& path) { return !path.empty() && std::ifstream(path).good(); }

std::uint64_t counter_of(const CanFrame& f) {
  std::uint64_t v = 0;
  std::memcpy(&v, f.data.data(), std::min<std::size_t>(f.len, sizeof v));
  return v;
}

std::string show(const CanFrame& f) { return format_candump_line(f, "if"); }

// Frames compare without their receive time and channel, and without flag_fdf: the kernel
// (Debian's 6.1 carries the CAN XL changes) sets CANFD_FDF on every FD frame it passes on,
// whether or not the sender did.
bool same(CanFrame a, CanFrame b) {
  a.timestamp_ns = b.timestamp_ns = 0;
  a.channel = b.channel = 0;
  a.flags &= static_cast<std::uint8_t>(~flag_fdf);
  b.flags &= static_cast<std::uint8_t>(~flag_fdf);
  return a == b;
}

// Deterministic mixes of frame kinds, the same on the sending and the checking side.
CanFrame classic_pattern(std::uint64_t i) {
  CanFrame f;
  const auto k = static_cast<std::uint8_t>(i % 6);
  switch (k) {
    case 0:
      f.id = 0x100U + static_cast<std::uint32_t>(i % 0x100);
      f.len = static_cast<std::uint8_t>(i % 9);
      break;
    case 1:
      f.id = 0x18DA0000U | static_cast<std::uint32_t>(i & 0xFFFF);
      f.flags = flag_extended;
      f.len = 8;
      break;
    case 2:
      f.id = 0x200;
      f.flags = flag_remote;
      f.len = static_cast<std::uint8_t>(i % 9);
      break;
    case 3:
      f.id = 0x7FF;
      f.len = 8;
      break;
    case 4:
      f.id = 0x123;
      f.flags = flag_extended;
      f.len = 3;
      break;
    default:
      f.id = 0x000;
      f.len = 0;
      break;
  }
  if (!f.is_remote()) {
    for (std::size_t b = 0; b < f.len; ++b) f.data[b] = static_cast<std::uint8_t>(i * 7 + b * 13);
    if (f.len == 8) std::memcpy(f.data.data(), &i, 4);
  }
  return f;
}

CanFrame fd_pattern(std::uint64_t i) {
  CanFrame f;
  const auto dlc = static_cast<std::uint8_t>(i % 16);
  const std::uint8_t extra[] = {0, flag_brs, flag_esi, flag_brs | flag_esi};
  f.flags = static_cast<std::uint8_t>(flag_fd | extra[(i / 16) % 4]);
  if ((i / 64) % 2 == 1) {
    f.flags |= flag_extended;
    f.id = 0x18DB33F1;
  } else {
    f.id = 0x7E0U + static_cast<std::uint32_t>(i % 8);
  }
  f.len = fd_dlc_to_len(dlc);
  for (std::size_t b = 0; b < f.len; ++b) f.data[b] = static_cast<std::uint8_t>(i + b * 3);
  return f;
}

CanFrame pattern(const std::string& name, std::uint64_t i) { return name == "fd" ? fd_pattern(i) : classic_pattern(i); }

void print_counters(const char* who, const SocketCanCounters& c) {
  std::printf(
      "%s: received=%llu error_frames=%llu kernel_drops=%llu bad_size=%llu sent=%llu send_retries=%llu "
      "send_dropped=%llu send_invalid=%llu send_errors=%llu\n",
      who, static_cast<unsigned long long>(c.frames_received), static_cast<unsigned long long>(c.error_frames),
      static_cast<unsigned long long>(c.kernel_drops), static_cast<unsigned long long>(c.bad_size_reads),
      static_cast<unsigned long long>(c.frames_sent), static_cast<unsigned long long>(c.send_retries),
      static_cast<unsigned long long>(c.send_dropped), static_cast<unsigned long long>(c.send_invalid),
      static_cast<unsigned long long>(c.send_errors));
}

// Receives up to `want` frames from `socket` within timeout_s.
std::vector<CanFrame> receive_n(SocketCan& socket, std::size_t want, double timeout_s) {
  std::vector<CanFrame> got;
  std::vector<CanFrame> batch(32);
  const auto deadline = Clock::now() + std::chrono::duration<double>(timeout_s);
  while (got.size() < want && Clock::now() < deadline) {
    const IoResult r = socket.receive(batch, 50);
    if (r.status != IoStatus::ok && r.status != IoStatus::timeout) {
      check(false, std::string("receive on ") + socket.options().interface + ": " + to_string(r.status) + " " +
                       std::strerror(r.error));
      break;
    }
    got.insert(got.end(), batch.begin(), batch.begin() + static_cast<std::ptrdiff_t>(r.frames));
  }
  return got;
}

void compare_sequences(const std::vector<CanFrame>& expected, const std::vector<CanFrame>& got,
                       const std::string& what) {
  check(got.size() == expected.size(),
        what + ": received " + std::to_string(got.size()) + " frames, expected " + std::to_string(expected.size()));
  std::size_t shown = 0;
  for (std::size_t i = 0; i < std::min(expected.size(), got.size()); ++i) {
    if (!same(expected[i], got[i]) && shown++ < 5) {
      check(false, what + ": frame " + std::to_string(i) + " is " + show(got[i]) + ", expected " + show(expected[i]));
    }
  }
  check(shown == 0, what + ": " + std::to_string(shown) + " frames differ");
}

SocketCanOptions options_for(const std::string& iface, bool fd) {
  SocketCanOptions o;
  o.interface = iface;
  o.fd = fd;
  o.receive_buffer_bytes = 8 << 20;  // room for bursts: the VM's single scheduler can starve us
  return o;
}

// --- recv-seq: cangen's incrementing stream, through the reader thread and the ring -------------

int cmd_recv_seq(const std::string& iface, std::uint32_t id, std::uint64_t count, double timeout_s,
                 const std::string& ready, std::size_t ring_capacity) {
  dl::daemon::FrameRing ring(ring_capacity);
  SocketCanOptions o = options_for(iface, false);
  o.ids = {CanId{id, false}};
  o.receive_buffer_bytes = 32 << 20;  // ~35 000 frames of slack, as a logger would configure
  dl::rt::Doorbell doorbell;
  SocketCanReader reader(o, ring, doorbell);
  touch(ready);

  std::vector<CanFrame> batch(256);
  std::uint64_t received = 0, gaps = 0, reordered = 0, wrong_frame = 0, ts_backwards = 0, ts_zero = 0;
  std::uint64_t first = 0, last = 0;
  std::int64_t first_ts = 0, last_ts = 0;
  const auto deadline = Clock::now() + std::chrono::duration<double>(timeout_s);
  while (received < count && Clock::now() < deadline) {
    const std::size_t n = ring.pop_bulk(batch);
    if (n == 0) {
      doorbell.wait_for(200'000'000, [&] { return ring.read_available() == 0; });  // as the daemon waits
      continue;
    }
    for (std::size_t i = 0; i < n; ++i) {
      const CanFrame& f = batch[i];
      if (f.id != id || f.flags != 0 || f.len != 8) ++wrong_frame;
      const std::uint64_t seq = counter_of(f);
      if (f.timestamp_ns <= 0) ++ts_zero;
      if (received == 0) {
        first = seq;
        first_ts = f.timestamp_ns;
      } else {
        if (seq < last + 1) ++reordered;
        if (seq > last + 1) gaps += seq - last - 1;
        if (f.timestamp_ns < last_ts) ++ts_backwards;
      }
      last = seq;
      last_ts = f.timestamp_ns;
      ++received;
    }
  }
  reader.stop();
  const ReaderStats s = reader.stats();
  const double span_s = static_cast<double>(last_ts - first_ts) * 1e-9;
  std::printf(
      "recv-seq: received=%llu first=%llu last=%llu gaps=%llu reordered=%llu wrong=%llu ts_backwards=%llu "
      "ts_zero=%llu kernel_drops=%llu ring_drops=%llu span_s=%.3f rate_fps=%.0f\n",
      static_cast<unsigned long long>(received), static_cast<unsigned long long>(first),
      static_cast<unsigned long long>(last), static_cast<unsigned long long>(gaps),
      static_cast<unsigned long long>(reordered), static_cast<unsigned long long>(wrong_frame),
      static_cast<unsigned long long>(ts_backwards), static_cast<unsigned long long>(ts_zero),
      static_cast<unsigned long long>(s.kernel_drops), static_cast<unsigned long long>(s.ring_drops), span_s,
      span_s > 0 ? static_cast<double>(received - 1) / span_s : 0.0);
  check(received == count, "received " + std::to_string(received) + " of " + std::to_string(count) + " frames");
  check(first == 0, "first counter is " + std::to_string(first) + ", cangen starts at 0");
  check(gaps == 0, std::to_string(gaps) + " frames missing in the sequence");
  check(reordered == 0, std::to_string(reordered) + " frames out of order");
  check(wrong_frame == 0, std::to_string(wrong_frame) + " frames with another id, kind or length");
  check(ts_backwards == 0, std::to_string(ts_backwards) + " kernel timestamps went backwards");
  check(ts_zero == 0, std::to_string(ts_zero) + " frames without a kernel timestamp");
  check(s.kernel_drops == 0, std::to_string(s.kernel_drops) + " frames dropped by the kernel (SO_RXQ_OVFL)");
  check(s.ring_drops == 0, std::to_string(s.ring_drops) + " frames dropped at the ring");
  check(s.link_downs == 0, "link reported down during a steady stream");
  return finish("recv-seq");
}

// --- send: our writer, for candump / our reader to see -----------------------------------------

int cmd_send(const std::string& iface, const std::string& pattern_name, std::uint64_t count, int gap_us,
             bool tolerate_down, const std::string& ready_wait, const std::string& refused_log) {
  std::ofstream refused(refused_log.empty() ? "/dev/null" : refused_log);
  const bool fd = pattern_name == "fd";
  SocketCanOptions o = options_for(iface, fd);
  o.receive = false;
  o.send_retries = 50;  // a burst on vcan can fill the socket's send buffer; we want every frame out
  CanLink link(o, LinkBackoff{5'000'000, 100'000'000});
  for (int i = 0; i < 1000 && !ready_wait.empty() && !exists(ready_wait); ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  check(ready_wait.empty() || exists(ready_wait), "the receiver never said ready (" + ready_wait + ")");
  std::uint64_t sent = 0, refused_down = 0, other = 0, downs_seen = 0, ups_seen = 0;
  for (std::uint64_t i = 0; i < count; ++i) {
    CanFrame f = pattern_name == "seq" ? CanFrame{} : pattern(pattern_name, i);
    if (pattern_name == "seq") {
      f.id = 0x42;
      f.len = 8;
      std::memcpy(f.data.data(), &i, sizeof i);
    }
    const LinkResult r = link.send(f);
    if (r.event == LinkEvent::down) ++downs_seen;
    if (r.event == LinkEvent::up) ++ups_seen;
    if (r.status == IoStatus::ok) {
      ++sent;
    } else if (r.status == IoStatus::link_down || r.status == IoStatus::no_device) {
      ++refused_down;
      refused << i << '\n';
    } else {
      ++other;
      if (other <= 3)
        std::printf("send %llu: %s %s\n", static_cast<unsigned long long>(i), to_string(r.status),
                    std::strerror(r.error));
    }
    if (gap_us > 0) std::this_thread::sleep_for(std::chrono::microseconds(gap_us));
  }
  print_counters("send", link.counters());
  std::printf("send: sent=%llu refused_down=%llu other=%llu downs=%llu ups=%llu\n",
              static_cast<unsigned long long>(sent), static_cast<unsigned long long>(refused_down),
              static_cast<unsigned long long>(other), static_cast<unsigned long long>(downs_seen),
              static_cast<unsigned long long>(ups_seen));
  check(other == 0, std::to_string(other) + " sends failed for another reason than the link being down");
  if (tolerate_down) {
    check(sent > 0, "nothing was sent");
  } else {
    check(sent == count, "sent " + std::to_string(sent) + " of " + std::to_string(count));
  }
  return finish("send");
}

// --- check-log: what candump printed is what we sent --------------------------------------------

int cmd_check_log(const std::string& log, const std::string& pattern_name, std::uint64_t count,
                  const std::string& iface) {
  CandumpReader reader(log);
  std::vector<CanFrame> got;
  CanFrame f;
  while (reader.next(f)) got.push_back(f);
  for (const LogDiagnostic& d : reader.diagnostics()) check(false, "candump output unreadable: " + d.to_string());
  check(reader.interfaces().size() == 1 && reader.interfaces()[0] == iface, "candump log is not all on " + iface);
  std::vector<CanFrame> expected;
  for (std::uint64_t i = 0; i < count; ++i) expected.push_back(pattern(pattern_name, i));
  compare_sequences(expected, got, "candump of our " + pattern_name + " frames");
  return finish("check-log");
}

// --- roundtrip: our writer to our reader, every FD length and flag, classic kinds ---------------

int cmd_roundtrip(const std::string& fd_iface, const std::string& classic_iface) {
  SocketCan rx(options_for(fd_iface, true));
  SocketCan tx(options_for(fd_iface, true));
  check(rx.fd_enabled() && tx.fd_enabled(), "kernel did not grant CAN_RAW_FD_FRAMES on " + fd_iface);
  check(tx.interface_fd_capable(), fd_iface + " is not FD-capable (mtu 72 expected)");
  std::printf("roundtrip: timestamps=%s rcvbuf=%d\n",
              rx.timestamp_source() == TimestampSource::hardware ? "hardware" : "software", rx.receive_buffer_bytes());
  std::vector<CanFrame> sent;
  for (std::uint64_t i = 0; i < 128; ++i) sent.push_back(fd_pattern(i));
  for (std::uint64_t i = 0; i < 24; ++i) sent.push_back(classic_pattern(i));  // classic on an FD socket
  CanFrame raw_dlc = classic_pattern(3);
  for (std::uint8_t dlc = 9; dlc <= 15; ++dlc) {
    raw_dlc.len8_dlc = dlc;
    sent.push_back(raw_dlc);
  }
  for (const CanFrame& f : sent) {
    const IoResult r = tx.send(f);
    check(r.status == IoStatus::ok, "send " + show(f) + ": " + to_string(r.status) + " " + std::strerror(r.error));
  }
  compare_sequences(sent, receive_n(rx, sent.size(), 10.0), "FD round trip on " + fd_iface);
  check(rx.counters().kernel_drops == 0, "kernel drops on " + fd_iface);
  print_counters("roundtrip rx", rx.counters());

  // A classic-only interface: FD may be granted on the socket, but an FD frame cannot go out.
  SocketCan classic(options_for(classic_iface, true));
  check(!classic.interface_fd_capable(), classic_iface + " claims CAN FD with mtu 16");
  const IoResult r = classic.send(fd_pattern(9));
  check(r.status == IoStatus::invalid, std::string("FD frame on a classic interface: ") + to_string(r.status));
  check(classic.counters().send_invalid == 1, "refused FD frame not counted");
  SocketCan no_fd(options_for(fd_iface, false));
  check(!no_fd.fd_enabled(), "FD granted without being asked");
  check(no_fd.send(fd_pattern(9)).status == IoStatus::invalid, "FD frame accepted on a socket without FD");
  return finish("roundtrip");
}

// --- recv-log: what canplayer replays from our CandumpWriter's file arrives intact --------------

int cmd_write_log(const std::string& path, std::uint64_t count) {
  CandumpWriter writer(path);
  for (std::uint64_t i = 0; i < count; ++i) {
    CanFrame f = classic_pattern(i);
    f.timestamp_ns = 1'700'000'000'000'000'000 + static_cast<std::int64_t>(i) * 1'000'000;
    writer.write(f, "vcan0");
    if (i % 50 == 3 && f.len == 8 && !f.is_remote()) {  // some 8-byte frames get a raw DLC 9..15
      f.len8_dlc = static_cast<std::uint8_t>(9 + (i / 50) % 7);
      writer.write(f, "vcan0");
    }
    if (i == 500) {  // an error frame, as a controller would log it
      CanFrame e;
      e.timestamp_ns = f.timestamp_ns;
      e.flags = flag_error;
      e.id = CAN_ERR_CRTL | CAN_ERR_CNT;
      e.len = CAN_ERR_DLC;
      e.data[1] = CAN_ERR_CRTL_TX_PASSIVE;
      e.data[6] = 128;
      writer.write(e, "vcan0");
    }
    CanFrame g = fd_pattern(i);
    g.timestamp_ns = f.timestamp_ns + 500'000;
    writer.write(g, "vcanfd0");
  }
  writer.close();
  std::printf("write-log: %llu frames to %s\n", static_cast<unsigned long long>(writer.frame_count()), path.c_str());
  return 0;
}

int cmd_recv_log(const std::string& log, const std::string& ready, double timeout_s) {
  CandumpReader reader(log);
  std::vector<CanFrame> want_classic, want_fd;
  CanFrame f;
  while (reader.next(f)) (reader.interfaces()[f.channel] == "vcanfd0" ? want_fd : want_classic).push_back(f);
  check(reader.error_count() == 0, "our own log has unreadable lines");
  SocketCan classic(options_for("vcan0", false));
  SocketCan fd(options_for("vcanfd0", true));
  touch(ready);
  std::vector<CanFrame> got_classic, got_fd;
  std::vector<CanFrame> batch(32);
  const auto deadline = Clock::now() + std::chrono::duration<double>(timeout_s);
  while ((got_classic.size() < want_classic.size() || got_fd.size() < want_fd.size()) && Clock::now() < deadline) {
    for (auto [sock, got] : {std::pair{&classic, &got_classic}, std::pair{&fd, &got_fd}}) {
      const IoResult r = sock->receive(batch, 5);
      got->insert(got->end(), batch.begin(), batch.begin() + static_cast<std::ptrdiff_t>(r.frames));
    }
  }
  std::printf("recv-log: vcan0 %zu of %zu frames, vcanfd0 %zu of %zu frames\n", got_classic.size(), want_classic.size(),
              got_fd.size(), want_fd.size());
  // can-utils 2020.11 (Debian 12) parses a raw DLC suffix "_9".."_F" but sends the frame with
  // DLC 8 (its cansend does the same): the kernel carries raw DLCs (vm: socket checks that),
  // canplayer does not. Count those instead of failing on them; every other field must match.
  std::uint64_t raw_dlc_not_replayed = 0;
  for (std::size_t i = 0; i < std::min(want_classic.size(), got_classic.size()); ++i) {
    if (want_classic[i].len8_dlc != 0 && got_classic[i].len8_dlc == 0) {
      want_classic[i].len8_dlc = 0;
      ++raw_dlc_not_replayed;
    }
  }
  std::printf("recv-log: %llu frames with a raw DLC were replayed by canplayer as DLC 8\n",
              static_cast<unsigned long long>(raw_dlc_not_replayed));
  compare_sequences(want_classic, got_classic, "canplayer replay on vcan0");
  compare_sequences(want_fd, got_fd, "canplayer replay on vcanfd0");
  check(classic.counters().kernel_drops == 0 && fd.counters().kernel_drops == 0, "kernel drops during the replay");
  return finish("recv-log");
}

// --- link-watch: the reader across vcan0 going down/up and away/back -----------------------------

// Every frame the sender got out must have arrived, with two exceptions the kernel imposes:
// frames in flight when the interface went down (sent just before the sender's refusals begin)
// and frames sent while our socket was being re-opened after ENODEV (nothing was bound to
// receive them). Across a plain down/up our socket stays bound, so after the link came back
// not one frame may be missing — nor before the first outage.
void account_for_frames(const std::vector<std::uint64_t>& seqs, const std::string& sender_log) {
  const std::uint64_t end = seqs.back() + 1;
  std::vector<char> state(end, 'L');  // L lost, R refused by the sender, G got
  std::ifstream in(sender_log);
  for (std::uint64_t seq; in >> seq;) {
    if (seq < end) state[seq] = 'R';
  }
  for (std::uint64_t seq : seqs) state[seq] = 'G';
  std::uint64_t in_flight = 0, after_up = 0, reopen_window = 0, before = 0, outages = 0;
  std::string ranges;
  for (std::uint64_t seq = seqs.front(); seq < end;) {
    if (state[seq] == 'G') {
      ++seq;
      continue;
    }
    // A run of missing frames (lost or refused): the lost ones before the first refusal were
    // in flight at the outage; lost ones after it, inside the run, are the recovery window.
    std::uint64_t run_end = seq;
    while (run_end < end && state[run_end] != 'G') ++run_end;
    std::uint64_t first_refused = run_end;
    for (std::uint64_t i = seq; i < run_end; ++i) {
      if (state[i] == 'R') {
        first_refused = i;
        break;
      }
    }
    const bool outage = first_refused != run_end;
    for (std::uint64_t i = seq; i < run_end; ++i) {
      if (state[i] != 'L') continue;
      if (outage && i < first_refused) {
        ++in_flight;
      } else if (outage && outages >= 1) {
        ++reopen_window;  // the second outage is the interface's removal
      } else if (outage) {
        ++after_up;
      } else {
        (outages == 0 ? before : after_up)++;
      }
    }
    ranges += " " + std::to_string(seq) + "-" + std::to_string(run_end - 1) + (outage ? "(outage)" : "(lost)");
    if (outage) ++outages;
    seq = run_end;
  }
  std::printf("link-watch: missing runs:%s\n", ranges.c_str());
  std::printf(
      "link-watch: lost in flight at an outage=%llu, after down/up (socket kept)=%llu, "
      "in the re-open window after re-create=%llu, before any outage=%llu\n",
      static_cast<unsigned long long>(in_flight), static_cast<unsigned long long>(after_up),
      static_cast<unsigned long long>(reopen_window), static_cast<unsigned long long>(before));
  check(outages == 2, "expected the sender to see 2 outages, saw " + std::to_string(outages));
  check(after_up == 0, std::to_string(after_up) + " frames sent after the link came back up never arrived");
  check(before == 0, std::to_string(before) + " frames lost before any outage");
}

int cmd_link_watch(const std::string& iface, const std::string& stop_file, std::uint64_t min_downs,
                   std::uint64_t min_after, double timeout_s, const std::string& ready, const std::string& sender_log) {
  dl::daemon::FrameRing ring(1 << 16);
  SocketCanOptions o = options_for(iface, false);
  o.ids = {CanId{0x42, false}};
  dl::rt::Doorbell doorbell;
  SocketCanReader reader(o, ring, doorbell, LinkBackoff{5'000'000, 200'000'000}, 20);
  touch(ready);
  std::vector<CanFrame> batch(256);
  std::uint64_t received = 0, reordered = 0, after_last_up = 0, last_seq = 0, seen_downs = 0, seen_ups = 0;
  bool first = true;
  std::vector<std::uint64_t> seqs;  // every sequence number received
  const auto deadline = Clock::now() + std::chrono::duration<double>(timeout_s);
  ReaderStats prev{};
  auto drain = [&] {
    for (std::size_t n; (n = ring.pop_bulk(batch)) > 0;) {
      for (std::size_t i = 0; i < n; ++i) {
        const std::uint64_t seq = counter_of(batch[i]);
        if (!first && seq <= last_seq) ++reordered;
        first = false;
        last_seq = seq;
        seqs.push_back(seq);
        ++received;
        ++after_last_up;
      }
    }
  };
  while (!exists(stop_file) && Clock::now() < deadline) {
    drain();
    const ReaderStats s = reader.stats();
    if (s.link_downs != prev.link_downs) {
      std::printf("link-watch: link down #%llu after %llu frames\n", static_cast<unsigned long long>(s.link_downs),
                  static_cast<unsigned long long>(received));
      seen_downs = s.link_downs;
    }
    if (s.reconnects != prev.reconnects) {
      std::printf("link-watch: reconnected #%llu (%llu re-open attempts failed so far)\n",
                  static_cast<unsigned long long>(s.reconnects), static_cast<unsigned long long>(s.reopen_failures));
      seen_ups = s.reconnects;
      after_last_up = 0;
    }
    prev = s;
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  drain();
  reader.stop();
  drain();
  const ReaderStats s = reader.stats();
  std::printf(
      "link-watch: received=%llu after_last_reconnect=%llu reordered=%llu downs=%llu reconnects=%llu "
      "reopen_failures=%llu kernel_drops=%llu ring_drops=%llu link_up=%d\n",
      static_cast<unsigned long long>(received), static_cast<unsigned long long>(after_last_up),
      static_cast<unsigned long long>(reordered), static_cast<unsigned long long>(s.link_downs),
      static_cast<unsigned long long>(s.reconnects), static_cast<unsigned long long>(s.reopen_failures),
      static_cast<unsigned long long>(s.kernel_drops), static_cast<unsigned long long>(s.ring_drops),
      s.link_up ? 1 : 0);
  check(exists(stop_file), "timed out before the test script finished");
  check(s.link_downs >= min_downs,
        "reader reported " + std::to_string(s.link_downs) + " link losses, expected " + std::to_string(min_downs));
  check(s.reconnects == s.link_downs,
        "reconnects " + std::to_string(s.reconnects) + " != losses " + std::to_string(s.link_downs));
  check(seen_downs == s.link_downs && seen_ups == s.reconnects, "events not all visible while running");
  check(s.link_up, "link not up at the end");
  check(after_last_up >= min_after, "only " + std::to_string(after_last_up) + " frames after the last reconnect");
  check(reordered == 0, std::to_string(reordered) + " frames out of order");
  check(s.kernel_drops == 0 && s.ring_drops == 0, "frames dropped while the link was up");
  if (!sender_log.empty() && !seqs.empty()) account_for_frames(seqs, sender_log);
  return finish("link-watch");
}

// --- errors: error frames surface as events with their class decoded ---------------------------

int cmd_errors(const std::string& iface) {
  SocketCan rx(options_for(iface, false));
  SocketCanOptions quiet_options = options_for(iface, false);
  quiet_options.error_mask = 0;
  SocketCan quiet(quiet_options);
  SocketCanOptions ctrl_only_options = options_for(iface, false);
  ctrl_only_options.error_mask = CAN_ERR_BUSOFF;
  SocketCan busoff_only(ctrl_only_options);
  SocketCan tx(options_for(iface, false));

  // What a controller reports: rx warning with counters, then bus-off; then a data frame.
  CanFrame warning;
  warning.flags = flag_error;
  warning.id = CAN_ERR_CRTL | CAN_ERR_CNT;
  warning.len = CAN_ERR_DLC;
  warning.data[1] = CAN_ERR_CRTL_RX_WARNING;
  warning.data[6] = 5;
  warning.data[7] = 96;
  CanFrame busoff;
  busoff.flags = flag_error;
  busoff.id = CAN_ERR_BUSOFF;
  busoff.len = CAN_ERR_DLC;
  CanFrame data = classic_pattern(3);
  for (const CanFrame& f : {warning, busoff, data}) {
    const IoResult r = tx.send(f);
    check(r.status == IoStatus::ok, "send " + show(f) + ": " + to_string(r.status) + " " + std::strerror(r.error));
  }
  const std::vector<CanFrame> got = receive_n(rx, 3, 5.0);
  compare_sequences({warning, busoff, data}, got, "error frames on " + iface);
  if (got.size() == 3) {
    const CanErrorInfo w = decode_error_frame(got[0]);
    std::printf("errors: [%s] state=%s; [%s] state=%s\n", describe(w).c_str(), to_string(w.state),
                describe(decode_error_frame(got[1])).c_str(), to_string(decode_error_frame(got[1]).state));
    check(got[0].is_error() && w.state == ControllerState::warning && w.rx_errors == 96, "rx warning not decoded");
    check(decode_error_frame(got[1]).state == ControllerState::bus_off, "bus-off not decoded");
  }
  check(rx.counters().error_frames == 2, "error frames counted: " + std::to_string(rx.counters().error_frames));
  compare_sequences({data}, receive_n(quiet, 1, 1.0), "socket with error_mask 0");
  compare_sequences({busoff, data}, receive_n(busoff_only, 2, 1.0), "socket with error_mask CAN_ERR_BUSOFF");
  return finish("errors");
}

// --- filter: kernel filters from ids of interest ------------------------------------------------

int cmd_filter(const std::string& iface) {
  SocketCanOptions o = options_for(iface, false);
  o.ids = {{0x100, false}, {0x18FEF100, true}, {0x7FF, false}};
  SocketCan filtered(o);
  check(filtered.kernel_filter_active(), "kernel filter not active");
  SocketCan all(options_for(iface, false));
  SocketCanOptions none_options = options_for(iface, false);
  none_options.receive = false;
  SocketCan none(none_options);
  SocketCan tx(options_for(iface, false));
  auto frame = [](std::uint32_t id, std::uint8_t flags) {
    CanFrame f;
    f.id = id;
    f.flags = flags;
    f.len = (flags & flag_remote) != 0 ? 2 : 1;
    if ((flags & flag_remote) == 0) f.data[0] = static_cast<std::uint8_t>(id);
    return f;
  };
  const std::vector<CanFrame> sent{frame(0x100, 0),
                                   frame(0x100, flag_extended),
                                   frame(0x101, 0),
                                   frame(0x18FEF100, flag_extended),
                                   frame(0x18FEF101, flag_extended),
                                   frame(0x7FF, flag_remote),
                                   frame(0x0FF, 0)};
  for (const CanFrame& f : sent) check(tx.send(f).status == IoStatus::ok, "send " + show(f));
  compare_sequences({sent[0], sent[3], sent[5]}, receive_n(filtered, 3, 2.0), "filtered socket");
  check(receive_n(filtered, 1, 0.3).empty(), "filtered socket received an unwanted frame");
  compare_sequences(sent, receive_n(all, sent.size(), 2.0), "unfiltered socket");
  check(receive_n(none, 1, 0.3).empty(), "send-only socket (receive = false) received a frame");
  // More ids than CAN_RAW_FILTER_MAX: everything is received and the socket says so.
  SocketCanOptions many = options_for(iface, false);
  for (std::uint32_t id = 0; id < 600; ++id) many.ids.push_back({id, true});
  SocketCan wide(many);
  check(!wide.kernel_filter_active(), "600 ids claimed a kernel filter (limit 512)");
  return finish("filter");
}

// --- drops: a receive queue too small for a burst; every kernel drop must be counted -----------

int cmd_drops(const std::string& iface, std::uint32_t id, std::uint64_t count, int rcvbuf_bytes,
              const std::string& ready, const std::string& sender_done) {
  SocketCanOptions o = options_for(iface, false);
  o.ids = {CanId{id, false}};
  o.receive_buffer_bytes = rcvbuf_bytes;
  SocketCan socket(o);
  touch(ready);
  // Read nothing while the burst arrives, so the kernel has to drop.
  for (int i = 0; i < 3000 && !exists(sender_done); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  check(exists(sender_done), "sender did not finish");
  std::vector<CanFrame> got = receive_n(socket, count, 1.0);
  // The kernel reports its running drop count with the next frame it delivers, so frames
  // dropped after the last queued one show up only then: send one more (counter = count).
  SocketCan tx(options_for(iface, false));
  CanFrame marker;
  marker.id = id;
  marker.len = 8;
  std::memcpy(marker.data.data(), &count, sizeof count);
  check(tx.send(marker).status == IoStatus::ok, "marker frame not sent");
  const std::vector<CanFrame> last = receive_n(socket, 1, 2.0);
  check(last.size() == 1 && counter_of(last[0]) == count, "marker frame not received");
  std::uint64_t gaps = 0;
  std::uint64_t expected = 0;
  for (const CanFrame& f : got) {
    const std::uint64_t seq = counter_of(f);
    if (seq > expected) gaps += seq - expected;
    expected = seq + 1;
  }
  gaps += count - expected;  // the ones missing after the last queued frame
  const SocketCanCounters& c = socket.counters();
  std::printf("drops: rcvbuf=%d burst=%llu received=%zu missing=%llu kernel_drops=%llu\n",
              socket.receive_buffer_bytes(), static_cast<unsigned long long>(count), got.size(),
              static_cast<unsigned long long>(gaps), static_cast<unsigned long long>(c.kernel_drops));
  check(c.kernel_drops > 0, "a " + std::to_string(socket.receive_buffer_bytes()) +
                                "-byte receive queue took a burst of " + std::to_string(count) + " without dropping");
  check(c.kernel_drops == gaps,
        "kernel_drops " + std::to_string(c.kernel_drops) + " != frames missing " + std::to_string(gaps));
  check(got.size() + gaps == count, "received + missing != sent");
  return finish("drops");
}

// --- dump: print what arrives, candump -L style (for looking, not checking) ---------------------

int cmd_dump(const std::string& iface, std::uint64_t count, double timeout_s, const std::string& ready) {
  SocketCan socket(options_for(iface, true));
  touch(ready);
  for (const CanFrame& f : receive_n(socket, count, timeout_s)) {
    std::printf("%s%s\n", format_candump_line(f, iface).c_str(),
                f.len8_dlc != 0 ? (" raw-dlc=" + std::to_string(f.len8_dlc)).c_str() : "");
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"can_probe: SocketCAN checks inside the test VM"};
  app.require_subcommand(1);
  std::string iface = "vcan0", ready, log, pattern_name = "classic", stop_file, ready_wait, refused_log;
  std::uint64_t count = 1000, min_downs = 1, min_after = 100;
  std::uint32_t id = 0x123;
  double timeout_s = 60;
  int gap_us = 0;
  bool tolerate_down = false;
  std::size_t ring_capacity = 1 << 16;

  auto* recv_seq =
      app.add_subcommand("recv-seq", "receive cangen -I ID -L 8 -D i: zero loss, in order, monotonic stamps");
  recv_seq->add_option("--iface", iface);
  recv_seq->add_option("--id", id)->required();
  recv_seq->add_option("--count", count)->required();
  recv_seq->add_option("--timeout-s", timeout_s);
  recv_seq->add_option("--ready", ready);
  recv_seq->add_option("--ring", ring_capacity);
  auto* send = app.add_subcommand("send", "send a pattern (classic, fd, seq) with our writer");
  send->add_option("--iface", iface);
  send->add_option("--pattern", pattern_name)->check(CLI::IsMember({"classic", "fd", "seq"}));
  send->add_option("--count", count)->required();
  send->add_option("--gap-us", gap_us);
  send->add_flag("--tolerate-down", tolerate_down);
  send->add_option("--wait-for", ready_wait);
  send->add_option("--refused-log", refused_log, "write the sequence numbers refused while the link was down");
  auto* check_log = app.add_subcommand("check-log", "compare a candump -L log with the pattern we sent");
  check_log->add_option("--log", log)->required();
  check_log->add_option("--pattern", pattern_name)->check(CLI::IsMember({"classic", "fd"}));
  check_log->add_option("--count", count)->required();
  check_log->add_option("--iface", iface);
  auto* roundtrip = app.add_subcommand("roundtrip", "FD and classic frames: our writer to our reader");
  std::string fd_iface = "vcanfd0";
  roundtrip->add_option("--fd-iface", fd_iface);
  roundtrip->add_option("--iface", iface);
  auto* write_log = app.add_subcommand("write-log", "write a candump log with CandumpWriter (vcan0 + vcanfd0)");
  write_log->add_option("--log", log)->required();
  write_log->add_option("--count", count);
  auto* recv_log = app.add_subcommand("recv-log", "receive what canplayer replays of a log, compare");
  recv_log->add_option("--log", log)->required();
  recv_log->add_option("--ready", ready);
  recv_log->add_option("--timeout-s", timeout_s);
  auto* link_watch = app.add_subcommand("link-watch", "reader across link down/up; until --stop-file exists");
  link_watch->add_option("--iface", iface);
  link_watch->add_option("--stop-file", stop_file)->required();
  link_watch->add_option("--min-downs", min_downs);
  link_watch->add_option("--min-after", min_after);
  link_watch->add_option("--timeout-s", timeout_s);
  link_watch->add_option("--ready", ready);
  link_watch->add_option("--sender-log", refused_log, "the sender's --refused-log, to account for every frame");
  auto* errors = app.add_subcommand("errors", "error frames: delivery by error mask, decoding");
  errors->add_option("--iface", iface);
  auto* filter = app.add_subcommand("filter", "kernel receive filters from ids of interest");
  filter->add_option("--iface", iface);
  auto* drops = app.add_subcommand("drops", "tiny receive queue, burst from cangen -I ID -L 8 -D i: drops counted");
  int rcvbuf_bytes = 4096;
  drops->add_option("--iface", iface);
  drops->add_option("--id", id)->required();
  drops->add_option("--count", count)->required();
  drops->add_option("--rcvbuf", rcvbuf_bytes);
  drops->add_option("--ready", ready);
  drops->add_option("--sender-done", stop_file)->required();
  auto* dump = app.add_subcommand("dump", "print COUNT frames received on IFACE");
  dump->add_option("--iface", iface);
  dump->add_option("--count", count);
  dump->add_option("--timeout-s", timeout_s);
  dump->add_option("--ready", ready);
  CLI11_PARSE(app, argc, argv);

  try {
    if (*recv_seq) return cmd_recv_seq(iface, id, count, timeout_s, ready, ring_capacity);
    if (*send) return cmd_send(iface, pattern_name, count, gap_us, tolerate_down, ready_wait, refused_log);
    if (*check_log) return cmd_check_log(log, pattern_name, count, iface);
    if (*roundtrip) return cmd_roundtrip(fd_iface, iface);
    if (*write_log) return cmd_write_log(log, count);
    if (*recv_log) return cmd_recv_log(log, ready, timeout_s);
    if (*link_watch) return cmd_link_watch(iface, stop_file, min_downs, min_after, timeout_s, ready, refused_log);
    if (*errors) return cmd_errors(iface);
    if (*filter) return cmd_filter(iface);
    if (*drops) return cmd_drops(iface, id, count, rcvbuf_bytes, ready, stop_file);
    if (*dump) return cmd_dump(iface, count, timeout_s, ready);
  } catch (const std::exception& e) {
    std::printf("FAIL: %s\n", e.what());
    return 1;
  }
  return 2;
}
