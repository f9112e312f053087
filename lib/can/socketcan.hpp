// socketcan.hpp — Linux SocketCAN (CAN_RAW) for reading and writing a bus, with no wrapper library.
//
// Design note. Two layers, both owning their resources (non-copyable, non-movable):
//
//   SocketCan  one CAN_RAW socket bound to one interface, set up once: CAN FD if asked (and we
//              record what the kernel granted and whether the interface itself carries FD),
//              kernel receive filters from the ids of interest (std and ext kept apart), error
//              frames by CAN_RAW_ERR_FILTER, kernel timestamps (SO_TIMESTAMPNS, or hardware
//              stamps through SO_TIMESTAMPING when the device advertises them), drop counting
//              (SO_RXQ_OVFL). Receiving is recvmmsg into buffers allocated at construction, so
//              no frame allocates; sending is non-blocking with a bounded retry on ENOBUFS.
//              Setup failures throw SocketCanError naming the interface, the step and the errno
//              text; after setup nothing throws and every outcome is a status plus a counter.
//   CanLink    a SocketCan that survives its interface going down or away. Either loss is an
//              event (down) with counters; so is the recovery (up). ENETDOWN (link set down,
//              bus-off restart) leaves the kernel's binding in place, so the socket is kept and
//              the link checked with exponential backoff — frames flow again the moment the
//              interface is up, nothing is lost to a re-open gap. ENODEV (interface removed)
//              drops the binding: frames still queued are delivered, then the socket is
//              re-opened with exponential backoff until the interface is back. Counters
//              survive re-opens.
//
// Frame kind comes from the byte count read (CAN_MTU = classic, CANFD_MTU = FD), as can-utils
// does. Error frames arrive as CanFrames with flag_error, `id` = the CAN_ERR_* class bits and
// the kernel's eight detail bytes; decode_error_frame() turns them into fields.
//
// Timestamps are CLOCK_REALTIME ns from the kernel (software) or, on devices with hardware
// stamps, the device's raw hardware clock — which need not be the Unix epoch; timestamp_source()
// says which. A hardware-mode frame that arrives without a hardware stamp falls back to the
// software stamp and is counted (hw_stamp_missing).
//
// Threads: a SocketCan/CanLink is used by one thread at a time (the reader's); counters() copies
// are for that thread, the daemon's SocketCanReader (daemon/socketcan_reader.hpp) publishes them to others.
#pragma once

#include <linux/can.h>

#include <cerrno>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include "can/can_frame.hpp"

namespace dl::can {

// An identifier of interest for the kernel receive filter.
struct CanId {
  std::uint32_t id = 0;
  bool extended = false;
  friend bool operator==(const CanId&, const CanId&) = default;
};

inline constexpr std::uint32_t all_error_classes = CAN_ERR_MASK;

struct SocketCanOptions {
  std::string interface;                         // e.g. "can0", "vcan0"
  bool fd = false;                               // ask for CAN FD frames (CAN_RAW_FD_FRAMES)
  std::vector<CanId> ids;                        // data frames to receive; empty = all of them
  bool receive = true;                           // false: a send-only socket (kernel filter passes nothing)
  std::uint32_t error_mask = all_error_classes;  // CAN_ERR_* classes to receive; 0 = none
  bool loopback = true;                          // CAN_RAW_LOOPBACK: other local sockets see what we send
  bool receive_own = false;                      // CAN_RAW_RECV_OWN_MSGS: this socket sees what it sends
  bool hardware_timestamps = true;               // use device stamps when the device advertises them
  int receive_buffer_bytes = 0;                  // SO_RCVBUF(FORCE) request; 0 = kernel default
  std::size_t batch = 32;                        // frames per recvmmsg call (buffers allocated once)
  int send_retries = 3;                          // extra attempts after ENOBUFS/EAGAIN before dropping
  std::int64_t send_retry_wait_ns = 200'000;     // wait for POLLOUT between attempts
  std::uint8_t channel = 0;                      // stamped into CanFrame::channel of received frames
};

enum class TimestampSource : std::uint8_t { software, hardware };

// Cumulative counters of one socket (CanLink sums them over re-opens).
struct SocketCanCounters {
  std::uint64_t frames_received = 0;   // data and error frames delivered to the caller
  std::uint64_t error_frames = 0;      // of which error frames
  std::uint64_t kernel_drops = 0;      // frames the kernel dropped on a full receive queue (SO_RXQ_OVFL)
  std::uint64_t bad_size_reads = 0;    // reads of neither CAN_MTU nor CANFD_MTU bytes, or truncated
  std::uint64_t hw_stamp_missing = 0;  // hardware mode, frame without a hardware stamp
  std::uint64_t frames_sent = 0;
  std::uint64_t send_retries = 0;  // ENOBUFS/EAGAIN met and retried
  std::uint64_t send_dropped = 0;  // gave up after send_retries: frame not sent
  std::uint64_t send_invalid = 0;  // frame refused before the kernel (see validate_for_send)
  std::uint64_t send_errors = 0;   // other send failures (link down included)
  SocketCanCounters& operator+=(const SocketCanCounters& other) noexcept;
};

enum class IoStatus : std::uint8_t {
  ok,           // receive: frames (possibly 0 on EINTR) delivered; send: sent
  timeout,      // receive: nothing within the timeout
  buffer_full,  // send: still ENOBUFS/EAGAIN after the retries; the frame was dropped (counted)
  link_down,    // ENETDOWN: the interface went down
  no_device,    // ENODEV/ENXIO: the interface went away
  invalid,      // send: the frame cannot be sent on this socket (see validate_for_send)
  error,        // anything else; `error` holds errno
};
[[nodiscard]] const char* to_string(IoStatus status) noexcept;

struct IoResult {
  std::size_t frames = 0;
  IoStatus status = IoStatus::ok;
  int error = 0;  // errno when status is not ok/timeout/invalid
};

class SocketCanError : public std::runtime_error {
 public:
  SocketCanError(const std::string& interface, const std::string& step, int error);
  [[nodiscard]] int error_code() const noexcept { return error_; }

 private:
  int error_;
};

class SocketCan {
 public:
  // Opens, configures and binds. Throws SocketCanError ("socketcan vcan0: bind: No such device").
  explicit SocketCan(SocketCanOptions options);
  ~SocketCan();
  SocketCan(const SocketCan&) = delete;
  SocketCan& operator=(const SocketCan&) = delete;
  SocketCan(SocketCan&&) = delete;
  SocketCan& operator=(SocketCan&&) = delete;

  // Receives up to min(out.size(), options.batch) frames. Waits up to timeout_ms (0: don't wait,
  // <0: forever) for the first one. Frames of unexpected size are skipped and counted.
  IoResult receive(std::span<CanFrame> out, int timeout_ms) noexcept;
  // Sends one frame without blocking; on ENOBUFS/EAGAIN retries a bounded number of times.
  IoResult send(const CanFrame& frame) noexcept;

  [[nodiscard]] bool link_up() const noexcept;  // IFF_UP of the interface, asked now
  // True while the interface of that name is still the one we bound to (deleting and
  // re-creating an interface gives it a new index; our binding died with the old one).
  [[nodiscard]] bool still_bound() const noexcept;
  // Reads and clears a pending socket error (SO_ERROR), e.g. the ENETDOWN the kernel leaves
  // on a socket bound while its interface was down. Returns it (0 if none).
  int take_pending_error() noexcept;
  [[nodiscard]] int native_handle() const noexcept { return fd_; }
  [[nodiscard]] const SocketCanOptions& options() const noexcept { return options_; }
  [[nodiscard]] int interface_index() const noexcept { return ifindex_; }
  [[nodiscard]] bool fd_enabled() const noexcept { return fd_enabled_; }          // granted by the kernel
  [[nodiscard]] bool interface_fd_capable() const noexcept { return iface_fd_; }  // MTU == CANFD_MTU
  [[nodiscard]] bool kernel_filter_active() const noexcept { return filter_active_; }
  [[nodiscard]] TimestampSource timestamp_source() const noexcept { return stamp_source_; }
  [[nodiscard]] int receive_buffer_bytes() const noexcept { return rcvbuf_bytes_; }  // as granted
  [[nodiscard]] const SocketCanCounters& counters() const noexcept { return counters_; }

 private:
  struct Buffers;
  void configure();
  void configure_timestamps();
  void configure_receive_buffer();
  void setopt(int level, int name, const void* value, std::size_t size, const char* step);
  std::size_t convert_received(std::size_t count, std::span<CanFrame> out) noexcept;
  IoResult send_bytes(const void* bytes, std::size_t size) noexcept;

  SocketCanOptions options_;
  int fd_ = -1;
  int ifindex_ = 0;
  bool fd_enabled_ = false;
  bool iface_fd_ = false;
  bool filter_active_ = false;
  TimestampSource stamp_source_ = TimestampSource::software;
  int rcvbuf_bytes_ = 0;
  std::uint32_t last_ovfl_ = 0;
  SocketCanCounters counters_;
  std::unique_ptr<Buffers> buffers_;
};

// --- CanLink: a socket that comes back ------------------------------------------------------

struct LinkBackoff {
  std::int64_t initial_ns = 10'000'000;  // first retry after 10 ms (the first is immediate)
  std::int64_t max_ns = 1'000'000'000;   // doubling up to 1 s
};

enum class LinkEvent : std::uint8_t { none, down, up };

struct LinkCounters {
  std::uint64_t downs = 0;             // times the link was lost
  std::uint64_t reconnects = 0;        // times the link came back (socket kept or re-opened)
  std::uint64_t reopen_attempts = 0;   // new sockets tried after ENODEV
  std::uint64_t reopen_failures = 0;   // of which failed (interface still missing, ...)
  std::uint64_t sends_while_down = 0;  // frames refused because the link was down
  std::uint64_t stale_errors = 0;      // a send met the ENETDOWN of a loss that had already ended
  int last_errno = 0;                  // of the last loss or failed re-open
};

struct LinkResult {
  std::size_t frames = 0;
  LinkEvent event = LinkEvent::none;
  IoStatus status = IoStatus::ok;  // of the underlying receive/send
  int error = 0;
};

class CanLink {
 public:
  // The first open must succeed (a wrong name or missing permission is a setup error and
  // throws SocketCanError); afterwards losses are recovered.
  explicit CanLink(SocketCanOptions options, LinkBackoff backoff = {});
  ~CanLink();
  CanLink(const CanLink&) = delete;
  CanLink& operator=(const CanLink&) = delete;
  CanLink(CanLink&&) = delete;
  CanLink& operator=(CanLink&&) = delete;

  // Receives frames. While down: delivers what the kept socket still has or receives, and
  // checks the link / re-opens when the backoff allows, waiting at most timeout_ms. A result
  // carries at most one event.
  LinkResult poll(std::span<CanFrame> out, int timeout_ms) noexcept;
  // Sends one frame; while down the frame is refused (status link_down, counted) and a due
  // re-open attempt is made first. A send after a loss gives up frames still queued for
  // receive on the old socket, so a link that both receives and sends should be polled.
  LinkResult send(const CanFrame& frame) noexcept;

  [[nodiscard]] bool up() const noexcept { return state_ == State::up; }
  [[nodiscard]] const LinkCounters& link_counters() const noexcept { return link_; }
  [[nodiscard]] SocketCanCounters counters() const noexcept;  // all sockets so far
  [[nodiscard]] const std::string& last_error() const noexcept { return last_error_; }
  [[nodiscard]] SocketCan* socket() noexcept { return socket_.get(); }  // null while re-opening
  [[nodiscard]] const SocketCanOptions& options() const noexcept { return options_; }

 private:
  // up: receiving. waiting: lost, socket kept (still bound after ENETDOWN; or holding frames
  // queued before an ENODEV), checking the link with backoff. closed: no socket, re-opening
  // with backoff.
  enum class State : std::uint8_t { up, waiting, closed };
  LinkEvent lose(const IoResult& cause) noexcept;
  LinkEvent try_recover(std::int64_t now_ns) noexcept;
  LinkEvent mark_up() noexcept;
  void schedule_next(std::int64_t now_ns) noexcept;
  void close_socket() noexcept;

  SocketCanOptions options_;
  LinkBackoff backoff_;
  std::unique_ptr<SocketCan> socket_;
  State state_ = State::up;
  bool unbound_ = false;              // the kept socket lost its binding (ENODEV)
  std::int64_t next_attempt_ns_ = 0;  // CLOCK_MONOTONIC
  std::int64_t delay_ns_ = 0;
  LinkCounters link_;
  SocketCanCounters closed_counters_;  // of sockets already closed
  std::string last_error_;
};

// --- pure helpers (no socket; unit-tested on any host) ---------------------------------------

// errno of a failed receive/send → status (ENETDOWN link_down, ENODEV/ENXIO no_device, else error).
[[nodiscard]] IoStatus status_of_errno(int error) noexcept;

// SocketCan::send's bounded retry, apart from the socket so it can be tested with a fake:
// `attempt()` makes one try and returns 0 (sent) or its errno; `wait(errno)` runs between tries.
// ENOBUFS/EAGAIN are retried up to `retries` more times (counted), then the frame is dropped
// (counted, buffer_full); EINTR is retried within the same budget; anything else ends at once.
template <typename Attempt, typename Wait>
IoResult send_with_retry(Attempt&& attempt, Wait&& wait, int retries, SocketCanCounters& counters) noexcept {
  for (int n = 0;; ++n) {
    const int e = attempt();
    if (e == 0) {
      ++counters.frames_sent;
      return {1, IoStatus::ok, 0};
    }
    const bool full = e == ENOBUFS || e == EAGAIN || e == EWOULDBLOCK;
    if (!full && !(e == EINTR && n < retries)) {
      ++counters.send_errors;
      return {0, status_of_errno(e), e};
    }
    if (n >= retries) {
      ++counters.send_dropped;
      return {0, IoStatus::buffer_full, e};
    }
    ++counters.send_retries;
    wait(e);
  }
}

// Kernel filters for the ids of interest: duplicates removed, std and ext distinguished (the EFF
// flag is part of the mask), remote frames of those ids pass. Empty ids → empty list.
[[nodiscard]] std::vector<can_filter> build_filters(std::span<const CanId> ids);

// Kernel buffer (CAN_MTU or CANFD_MTU bytes read) → CanFrame. False for any other size.
bool from_kernel(const void* bytes, std::size_t size, CanFrame& out) noexcept;
// CanFrame → kernel buffer; returns the bytes to write (CAN_MTU or CANFD_MTU), 0 if invalid.
std::size_t to_kernel(const CanFrame& frame, canfd_frame& out) noexcept;
// Why a frame cannot be sent (nullptr if it can): id out of range, classic len > 8, FD length
// not an FD step, remote FD frame, FD on a socket without FD.
[[nodiscard]] const char* validate_for_send(const CanFrame& frame, bool fd_enabled) noexcept;

enum class ControllerState : std::uint8_t { unknown, active, warning, passive, bus_off };

// An error frame taken apart (linux/can/error.h). Fields that the frame's classes do not cover
// are zero.
struct CanErrorInfo {
  std::uint32_t classes = 0;              // CAN_ERR_* class bits
  std::uint8_t lost_arbitration_bit = 0;  // CAN_ERR_LOSTARB: bit number, 0 = unspecified
  std::uint8_t controller = 0;            // CAN_ERR_CRTL: CAN_ERR_CRTL_* bits
  std::uint8_t protocol_type = 0;         // CAN_ERR_PROT: CAN_ERR_PROT_* bits
  std::uint8_t protocol_location = 0;     // CAN_ERR_PROT: CAN_ERR_PROT_LOC_*
  std::uint8_t transceiver = 0;           // CAN_ERR_TRX: CAN_ERR_TRX_*
  bool counters_valid = false;            // CAN_ERR_CNT
  std::uint8_t tx_errors = 0;
  std::uint8_t rx_errors = 0;
  ControllerState state = ControllerState::unknown;  // what the frame says the controller is in
};
[[nodiscard]] CanErrorInfo decode_error_frame(const CanFrame& frame) noexcept;
// "controller(rx-warning) protocol(stuff)@data bus-error counters tx=0 rx=97", for logs.
[[nodiscard]] std::string describe(const CanErrorInfo& info);
[[nodiscard]] const char* to_string(ControllerState state) noexcept;

}  // namespace dl::can
