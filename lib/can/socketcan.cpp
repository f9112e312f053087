// socketcan.cpp — see socketcan.hpp for the design note.
#include "can/socketcan.hpp"

#include <linux/can/error.h>
#include <linux/can/raw.h>
#include <linux/errqueue.h>
#include <linux/ethtool.h>
#include <linux/net_tstamp.h>
#include <linux/sockios.h>
#include <net/if.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <thread>
#include <utility>

namespace dl::can {

namespace {

// Room for every control message we ask for (SO_TIMESTAMPING carries three timespecs, plus
// SO_TIMESTAMPNS and SO_RXQ_OVFL), with slack for the kernel's alignment.
constexpr std::size_t control_bytes =
    CMSG_SPACE(sizeof(scm_timestamping)) + CMSG_SPACE(sizeof(timespec)) + CMSG_SPACE(sizeof(std::uint32_t)) + 64;

std::int64_t to_ns(const timespec& ts) noexcept {
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + static_cast<std::int64_t>(ts.tv_nsec);
}

std::int64_t monotonic_ns() noexcept {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return to_ns(ts);
}

ifreq make_ifreq(const std::string& name) noexcept {
  ifreq ifr{};
  std::memcpy(ifr.ifr_name, name.data(), std::min(name.size(), sizeof ifr.ifr_name - 1));
  return ifr;
}

std::string errno_text(int error) {
  char buf[128];
  // GNU strerror_r returns the message pointer (which may not be buf).
  return ::strerror_r(error, buf, sizeof buf);
}

}  // namespace

// --- errors and counters -------------------------------------------------------------------

SocketCanError::SocketCanError(const std::string& interface, const std::string& step, int error)
    : std::runtime_error("socketcan " + (interface.empty() ? std::string("(no interface)") : interface) + ": " + step +
                         ": " + errno_text(error)),
      error_(error) {}

SocketCanCounters& SocketCanCounters::operator+=(const SocketCanCounters& o) noexcept {
  frames_received += o.frames_received;
  error_frames += o.error_frames;
  kernel_drops += o.kernel_drops;
  bad_size_reads += o.bad_size_reads;
  hw_stamp_missing += o.hw_stamp_missing;
  frames_sent += o.frames_sent;
  send_retries += o.send_retries;
  send_dropped += o.send_dropped;
  send_invalid += o.send_invalid;
  send_errors += o.send_errors;
  return *this;
}

IoStatus status_of_errno(int error) noexcept {
  switch (error) {
    case ENETDOWN:
      return IoStatus::link_down;
    case ENODEV:
    case ENXIO:
      return IoStatus::no_device;
    default:
      return IoStatus::error;
  }
}

const char* to_string(IoStatus status) noexcept {
  switch (status) {
    case IoStatus::ok:
      return "ok";
    case IoStatus::timeout:
      return "timeout";
    case IoStatus::buffer_full:
      return "buffer full";
    case IoStatus::link_down:
      return "link down";
    case IoStatus::no_device:
      return "no device";
    case IoStatus::invalid:
      return "invalid frame";
    case IoStatus::error:
      return "error";
  }
  return "?";
}

// --- SocketCan -----------------------------------------------------------------------------

// One slot per frame of a recvmmsg batch: the frame buffer, its iovec, its control buffer.
struct SocketCan::Buffers {
  struct alignas(cmsghdr) Control {
    unsigned char bytes[control_bytes];
  };
  explicit Buffers(std::size_t batch) : frames(batch), iov(batch), control(batch), msgs(batch) {
    for (std::size_t i = 0; i < batch; ++i) {
      iov[i].iov_base = &frames[i];
      iov[i].iov_len = sizeof(canfd_frame);
      msgs[i].msg_hdr.msg_iov = &iov[i];
      msgs[i].msg_hdr.msg_iovlen = 1;
      msgs[i].msg_hdr.msg_control = control[i].bytes;
    }
  }
  std::vector<canfd_frame> frames;
  std::vector<iovec> iov;
  std::vector<Control> control;
  std::vector<mmsghdr> msgs;
};

SocketCan::SocketCan(SocketCanOptions options) : options_(std::move(options)) {
  const std::string& name = options_.interface;
  if (name.empty() || name.size() >= IFNAMSIZ) {
    throw SocketCanError(name, "interface name must be 1.." + std::to_string(IFNAMSIZ - 1) + " characters", EINVAL);
  }
  if (options_.batch == 0 || options_.batch > 1024) {
    throw SocketCanError(name, "batch must be 1..1024, got " + std::to_string(options_.batch), EINVAL);
  }
  fd_ = ::socket(PF_CAN, SOCK_RAW | SOCK_CLOEXEC, CAN_RAW);
  if (fd_ < 0) {
    const int e = errno;
    throw SocketCanError(name,
                         e == EAFNOSUPPORT || e == EPROTONOSUPPORT
                             ? "socket(PF_CAN, SOCK_RAW, CAN_RAW) (kernel without CAN: modprobe can-raw)"
                             : "socket(PF_CAN, SOCK_RAW, CAN_RAW)",
                         e);
  }
  try {
    configure();
    buffers_ = std::make_unique<Buffers>(options_.batch);
  } catch (...) {
    ::close(fd_);
    throw;
  }
}

SocketCan::~SocketCan() {
  if (fd_ >= 0) ::close(fd_);
}

void SocketCan::setopt(int level, int name, const void* value, std::size_t size, const char* step) {
  if (::setsockopt(fd_, level, name, value, static_cast<socklen_t>(size)) != 0) {
    throw SocketCanError(options_.interface, step, errno);
  }
}

void SocketCan::configure() {
  ifreq ifr = make_ifreq(options_.interface);
  if (::ioctl(fd_, SIOCGIFINDEX, &ifr) != 0) throw SocketCanError(options_.interface, "interface lookup", errno);
  ifindex_ = ifr.ifr_ifindex;
  if (::ioctl(fd_, SIOCGIFMTU, &ifr) != 0) throw SocketCanError(options_.interface, "SIOCGIFMTU", errno);
  iface_fd_ = ifr.ifr_mtu >= static_cast<int>(CANFD_MTU);

  if (options_.fd) {
    // As candump does: ask, then read back what the kernel granted; an old kernel refusing is
    // reported through fd_enabled(), not thrown, so a classic-only bus still works.
    const int on = 1;
    if (::setsockopt(fd_, SOL_CAN_RAW, CAN_RAW_FD_FRAMES, &on, sizeof on) == 0) {
      int granted = 0;
      socklen_t len = sizeof granted;
      fd_enabled_ = ::getsockopt(fd_, SOL_CAN_RAW, CAN_RAW_FD_FRAMES, &granted, &len) == 0 && granted != 0;
    }
  }

  const std::vector<can_filter> filters = build_filters(options_.ids);
  if (!options_.receive) {
    // An empty filter list makes the kernel deliver no data frames to this socket at all.
    setopt(SOL_CAN_RAW, CAN_RAW_FILTER, nullptr, 0, "CAN_RAW_FILTER (none)");
    filter_active_ = true;
  } else if (!filters.empty() && filters.size() <= CAN_RAW_FILTER_MAX) {
    setopt(SOL_CAN_RAW, CAN_RAW_FILTER, filters.data(), filters.size() * sizeof(can_filter), "CAN_RAW_FILTER");
    filter_active_ = true;
  }
  // More ids than the kernel takes (CAN_RAW_FILTER_MAX): receive everything (kernel_filter_active()
  // says so) rather than fail — the decoder ignores unknown ids anyway.

  const can_err_mask_t err_mask = options_.receive ? options_.error_mask & CAN_ERR_MASK : 0;
  setopt(SOL_CAN_RAW, CAN_RAW_ERR_FILTER, &err_mask, sizeof err_mask, "CAN_RAW_ERR_FILTER");
  const int loopback = options_.loopback ? 1 : 0;
  setopt(SOL_CAN_RAW, CAN_RAW_LOOPBACK, &loopback, sizeof loopback, "CAN_RAW_LOOPBACK");
  const int own = options_.receive_own ? 1 : 0;
  setopt(SOL_CAN_RAW, CAN_RAW_RECV_OWN_MSGS, &own, sizeof own, "CAN_RAW_RECV_OWN_MSGS");
  const int ovfl = 1;
  setopt(SOL_SOCKET, SO_RXQ_OVFL, &ovfl, sizeof ovfl, "SO_RXQ_OVFL");
  configure_timestamps();
  configure_receive_buffer();

  sockaddr_can addr{};
  addr.can_family = AF_CAN;
  addr.can_ifindex = ifindex_;
  if (::bind(fd_, reinterpret_cast<const sockaddr*>(&addr), sizeof addr) != 0) {
    throw SocketCanError(options_.interface, "bind", errno);
  }
}

void SocketCan::configure_timestamps() {
  if (options_.hardware_timestamps) {
    ethtool_ts_info info{};
    info.cmd = ETHTOOL_GET_TS_INFO;
    ifreq ifr = make_ifreq(options_.interface);
    ifr.ifr_data = reinterpret_cast<char*>(&info);
    constexpr std::uint32_t hw = SOF_TIMESTAMPING_RX_HARDWARE | SOF_TIMESTAMPING_RAW_HARDWARE;
    if (::ioctl(fd_, SIOCETHTOOL, &ifr) == 0 && (info.so_timestamping & hw) == hw) {
      // Software stamps too, so a frame the device did not stamp still gets a kernel time.
      const int flags = SOF_TIMESTAMPING_RX_HARDWARE | SOF_TIMESTAMPING_RAW_HARDWARE | SOF_TIMESTAMPING_RX_SOFTWARE |
                        SOF_TIMESTAMPING_SOFTWARE;
      if (::setsockopt(fd_, SOL_SOCKET, SO_TIMESTAMPING, &flags, sizeof flags) == 0) {
        stamp_source_ = TimestampSource::hardware;
        return;
      }
    }
  }
  const int on = 1;
  setopt(SOL_SOCKET, SO_TIMESTAMPNS, &on, sizeof on, "SO_TIMESTAMPNS");
  stamp_source_ = TimestampSource::software;
}

void SocketCan::configure_receive_buffer() {
  if (options_.receive_buffer_bytes > 0) {
    // FORCE passes net.core.rmem_max but needs CAP_NET_ADMIN; fall back to the capped request.
    const int bytes = options_.receive_buffer_bytes;
    if (::setsockopt(fd_, SOL_SOCKET, SO_RCVBUFFORCE, &bytes, sizeof bytes) != 0) {
      setopt(SOL_SOCKET, SO_RCVBUF, &bytes, sizeof bytes, "SO_RCVBUF");
    }
  }
  socklen_t len = sizeof rcvbuf_bytes_;
  if (::getsockopt(fd_, SOL_SOCKET, SO_RCVBUF, &rcvbuf_bytes_, &len) != 0) rcvbuf_bytes_ = 0;
}

bool SocketCan::link_up() const noexcept {
  ifreq ifr = make_ifreq(options_.interface);
  if (::ioctl(fd_, SIOCGIFFLAGS, &ifr) != 0) return false;
  return (ifr.ifr_flags & IFF_UP) != 0;
}

bool SocketCan::still_bound() const noexcept {
  ifreq ifr = make_ifreq(options_.interface);
  return ::ioctl(fd_, SIOCGIFINDEX, &ifr) == 0 && ifr.ifr_ifindex == ifindex_;
}

int SocketCan::take_pending_error() noexcept {
  int error = 0;
  socklen_t len = sizeof error;
  if (::getsockopt(fd_, SOL_SOCKET, SO_ERROR, &error, &len) != 0) return errno;
  return error;
}

IoResult SocketCan::receive(std::span<CanFrame> out, int timeout_ms) noexcept {
  const std::size_t n = std::min(out.size(), options_.batch);
  if (n == 0) return {};
  for (std::size_t i = 0; i < n; ++i) {
    // The kernel overwrites both on every call.
    buffers_->msgs[i].msg_hdr.msg_controllen = control_bytes;
    buffers_->msgs[i].msg_hdr.msg_flags = 0;
  }
  int got = ::recvmmsg(fd_, buffers_->msgs.data(), static_cast<unsigned>(n), MSG_DONTWAIT, nullptr);
  if (got < 0 && (errno == EAGAIN || errno == EWOULDBLOCK) && timeout_ms != 0) {
    pollfd pfd{fd_, POLLIN, 0};
    const int ready = ::poll(&pfd, 1, timeout_ms);
    if (ready == 0) return {0, IoStatus::timeout, 0};
    if (ready < 0) return errno == EINTR ? IoResult{} : IoResult{0, IoStatus::error, errno};
    got = ::recvmmsg(fd_, buffers_->msgs.data(), static_cast<unsigned>(n), MSG_DONTWAIT, nullptr);
  }
  if (got < 0) {
    const int e = errno;
    if (e == EAGAIN || e == EWOULDBLOCK) return {0, IoStatus::timeout, 0};
    if (e == EINTR) return {};
    return {0, status_of_errno(e), e};
  }
  return {convert_received(static_cast<std::size_t>(got), out), IoStatus::ok, 0};
}

std::size_t SocketCan::convert_received(std::size_t count, std::span<CanFrame> out) noexcept {
  std::size_t delivered = 0;
  for (std::size_t i = 0; i < count; ++i) {
    msghdr& hdr = buffers_->msgs[i].msg_hdr;
    CanFrame& frame = out[delivered];
    if ((hdr.msg_flags & MSG_TRUNC) != 0 || !from_kernel(&buffers_->frames[i], buffers_->msgs[i].msg_len, frame)) {
      ++counters_.bad_size_reads;
      continue;
    }
    std::int64_t software_ns = 0;
    std::int64_t hardware_ns = 0;
    for (cmsghdr* c = CMSG_FIRSTHDR(&hdr); c != nullptr; c = CMSG_NXTHDR(&hdr, c)) {
      if (c->cmsg_level != SOL_SOCKET) continue;
      if (c->cmsg_type == SO_TIMESTAMPNS) {
        timespec ts{};
        std::memcpy(&ts, CMSG_DATA(c), sizeof ts);
        software_ns = to_ns(ts);
      } else if (c->cmsg_type == SO_TIMESTAMPING) {
        scm_timestamping stamps{};
        std::memcpy(&stamps, CMSG_DATA(c), sizeof stamps);
        software_ns = to_ns(stamps.ts[0]);
        hardware_ns = to_ns(stamps.ts[2]);
      } else if (c->cmsg_type == SO_RXQ_OVFL) {
        // The kernel's running drop count for this socket; 32 bits, so take the wrapped delta.
        std::uint32_t dropped = 0;
        std::memcpy(&dropped, CMSG_DATA(c), sizeof dropped);
        counters_.kernel_drops += static_cast<std::uint32_t>(dropped - last_ovfl_);
        last_ovfl_ = dropped;
      }
    }
    if (stamp_source_ == TimestampSource::hardware && hardware_ns == 0) ++counters_.hw_stamp_missing;
    frame.timestamp_ns = (stamp_source_ == TimestampSource::hardware && hardware_ns != 0) ? hardware_ns : software_ns;
    frame.channel = options_.channel;
    if (frame.is_error()) ++counters_.error_frames;
    ++counters_.frames_received;
    ++delivered;
  }
  return delivered;
}

IoResult SocketCan::send(const CanFrame& frame) noexcept {
  if (validate_for_send(frame, fd_enabled_) != nullptr || (frame.is_fd() && !iface_fd_)) {
    ++counters_.send_invalid;
    return {0, IoStatus::invalid, 0};
  }
  canfd_frame buffer{};
  const std::size_t size = to_kernel(frame, buffer);
  return send_bytes(&buffer, size);
}

IoResult SocketCan::send_bytes(const void* bytes, std::size_t size) noexcept {
  auto attempt = [&]() noexcept {
    const ssize_t written = ::send(fd_, bytes, size, MSG_DONTWAIT | MSG_NOSIGNAL);
    if (written == static_cast<ssize_t>(size)) return 0;
    return written < 0 ? errno : EIO;  // a short write of a CAN frame would be a kernel bug
  };
  auto wait = [&](int error) noexcept {
    if (error == ENOBUFS) {
      // The device queue is full; POLLOUT only tracks the socket buffer, so wait a fixed time.
      std::this_thread::sleep_for(std::chrono::nanoseconds(options_.send_retry_wait_ns));
    } else {
      pollfd pfd{fd_, POLLOUT, 0};
      const timespec wait_ts{0, static_cast<long>(std::min<std::int64_t>(options_.send_retry_wait_ns, 999'999'999))};
      ::ppoll(&pfd, 1, &wait_ts, nullptr);
    }
  };
  return send_with_retry(attempt, wait, options_.send_retries, counters_);
}

// --- CanLink -------------------------------------------------------------------------------

CanLink::CanLink(SocketCanOptions options, LinkBackoff backoff)
    : options_(std::move(options)), backoff_(backoff), socket_(std::make_unique<SocketCan>(options_)) {}

CanLink::~CanLink() = default;

SocketCanCounters CanLink::counters() const noexcept {
  SocketCanCounters sum = closed_counters_;
  if (socket_) sum += socket_->counters();
  return sum;
}

LinkEvent CanLink::lose(const IoResult& cause) noexcept {
  ++link_.downs;
  link_.last_errno = cause.error;
  // ENETDOWN leaves the socket bound (the kernel keeps the binding of a downed interface), so
  // we keep it: frames flow again the moment the link is up, with no re-open gap. ENODEV means
  // the interface was unregistered and the binding is gone: only a new socket helps.
  unbound_ = cause.status != IoStatus::link_down;
  state_ = State::waiting;
  delay_ns_ = 0;
  next_attempt_ns_ = 0;
  try {
    last_error_ = "socketcan " + options_.interface + ": " + to_string(cause.status) + ": " + errno_text(cause.error);
  } catch (...) {
    // No memory for the message: the counters still tell the story.
  }
  return LinkEvent::down;
}

void CanLink::close_socket() noexcept {
  if (socket_) closed_counters_ += socket_->counters();
  socket_.reset();
  state_ = State::closed;
}

void CanLink::schedule_next(std::int64_t now_ns) noexcept {
  delay_ns_ = delay_ns_ == 0 ? backoff_.initial_ns : std::min(delay_ns_ * 2, backoff_.max_ns);
  next_attempt_ns_ = now_ns + delay_ns_;
}

LinkEvent CanLink::mark_up() noexcept {
  state_ = State::up;
  ++link_.reconnects;
  return LinkEvent::up;
}

LinkEvent CanLink::try_recover(std::int64_t now_ns) noexcept {
  if (state_ == State::waiting) {
    // The name may now belong to a new interface (deleted and re-created while we waited,
    // which the kept socket may not have been told yet): then only a new socket helps.
    if (unbound_ || !socket_->still_bound()) {
      close_socket();
    } else {
      // Clear the loss's error first, then look: a loss after this sets a fresh error.
      socket_->take_pending_error();
      if (socket_->link_up()) return mark_up();
      schedule_next(now_ns);
      return LinkEvent::none;
    }
  }
  ++link_.reopen_attempts;
  try {
    socket_ = std::make_unique<SocketCan>(options_);
    unbound_ = false;
    if (socket_->link_up()) return mark_up();
    state_ = State::waiting;  // bound to an interface that is down: wait for it, bound
    link_.last_errno = ENETDOWN;
    last_error_ = "socketcan " + options_.interface + ": re-opened, interface is down";
    schedule_next(now_ns);
    return LinkEvent::none;
  } catch (const SocketCanError& e) {
    link_.last_errno = e.error_code();
    last_error_ = e.what();
  } catch (...) {
    link_.last_errno = ENOMEM;
  }
  ++link_.reopen_failures;
  schedule_next(now_ns);
  return LinkEvent::none;
}

LinkResult CanLink::poll(std::span<CanFrame> out, int timeout_ms) noexcept {
  if (state_ == State::up) {
    const IoResult r = socket_->receive(out, timeout_ms);
    if (r.status == IoStatus::link_down || r.status == IoStatus::no_device || r.status == IoStatus::error) {
      return {0, lose(r), r.status, r.error};
    }
    return {r.frames, LinkEvent::none, r.status, r.error};
  }
  std::int64_t now = monotonic_ns();
  std::int64_t wait_ns = std::max<std::int64_t>(next_attempt_ns_ - now, 0);
  if (timeout_ms >= 0) wait_ns = std::min<std::int64_t>(wait_ns, std::int64_t{timeout_ms} * 1'000'000);
  if (state_ == State::waiting) {
    // Frames still queued from before the loss, or arriving after the link came back, are
    // real frames: hand them out. Waiting on the socket also wakes us when traffic resumes.
    const int wait_ms = unbound_ ? 0 : static_cast<int>((wait_ns + 999'999) / 1'000'000);
    const IoResult r = socket_->receive(out, wait_ms);
    if (r.frames > 0) return {r.frames, LinkEvent::none, IoStatus::ok, 0};
    if (r.status == IoStatus::no_device || r.status == IoStatus::error) unbound_ = true;
  } else if (wait_ns > 0) {
    std::this_thread::sleep_for(std::chrono::nanoseconds(wait_ns));
  }
  now = monotonic_ns();
  if (now < next_attempt_ns_) return {0, LinkEvent::none, IoStatus::timeout, 0};
  const LinkEvent event = try_recover(now);
  return {0, event, event == LinkEvent::up ? IoStatus::ok : IoStatus::link_down,
          event == LinkEvent::up ? 0 : link_.last_errno};
}

LinkResult CanLink::send(const CanFrame& frame) noexcept {
  LinkEvent event = LinkEvent::none;
  if (state_ != State::up) {
    const std::int64_t now = monotonic_ns();
    if (now >= next_attempt_ns_) event = try_recover(now);
  }
  if (state_ != State::up) {
    ++link_.sends_while_down;
    return {0, event, IoStatus::link_down, ENETDOWN};
  }
  IoResult r = socket_->send(frame);
  // A socket that only sends never saw the outage: the kernel left its ENETDOWN pending, and the
  // first send after the link came back reports it. The interface is up: clear it, send again.
  if (r.status == IoStatus::link_down && socket_->link_up()) {
    ++link_.stale_errors;
    socket_->take_pending_error();
    r = socket_->send(frame);
  }
  if (r.status == IoStatus::link_down || r.status == IoStatus::no_device) return {0, lose(r), r.status, r.error};
  return {r.frames, event, r.status, r.error};
}

// --- pure helpers --------------------------------------------------------------------------

std::vector<can_filter> build_filters(std::span<const CanId> ids) {
  std::vector<CanId> unique(ids.begin(), ids.end());
  std::sort(unique.begin(), unique.end(),
            [](const CanId& a, const CanId& b) { return a.extended != b.extended ? b.extended : a.id < b.id; });
  unique.erase(std::unique(unique.begin(), unique.end()), unique.end());
  std::vector<can_filter> filters;
  filters.reserve(unique.size());
  for (const CanId& c : unique) {
    // EFF in the mask keeps std 0x123 and ext 0x00000123 apart; RTR is not in the mask, so a
    // remote request for a wanted id passes too.
    if (c.extended) {
      filters.push_back({(c.id & CAN_EFF_MASK) | CAN_EFF_FLAG, CAN_EFF_MASK | CAN_EFF_FLAG});
    } else {
      filters.push_back({c.id & CAN_SFF_MASK, CAN_SFF_MASK | CAN_EFF_FLAG});
    }
  }
  return filters;
}

bool from_kernel(const void* bytes, std::size_t size, CanFrame& out) noexcept {
  out = CanFrame{};
  canid_t can_id = 0;
  if (size == CAN_MTU) {
    can_frame cf{};
    std::memcpy(&cf, bytes, sizeof cf);
    can_id = cf.can_id;
    out.len = std::min<std::uint8_t>(cf.len, CAN_MAX_DLEN);
    if (out.len == CAN_MAX_DLEN && cf.len8_dlc > CAN_MAX_DLEN && cf.len8_dlc <= CAN_MAX_RAW_DLC)
      out.len8_dlc = cf.len8_dlc;
    if ((can_id & CAN_RTR_FLAG) == 0 || (can_id & CAN_ERR_FLAG) != 0) std::memcpy(out.data.data(), cf.data, out.len);
  } else if (size == CANFD_MTU) {
    canfd_frame cf{};
    std::memcpy(&cf, bytes, sizeof cf);
    can_id = cf.can_id & ~canid_t{CAN_RTR_FLAG};  // no remote frames in CAN FD
    out.flags |= flag_fd;
    if ((cf.flags & CANFD_BRS) != 0) out.flags |= flag_brs;
    if ((cf.flags & CANFD_ESI) != 0) out.flags |= flag_esi;
    if ((cf.flags & CANFD_FDF) != 0) out.flags |= flag_fdf;
    out.len = std::min<std::uint8_t>(cf.len, CANFD_MAX_DLEN);
    std::memcpy(out.data.data(), cf.data, out.len);
  } else {
    return false;
  }
  if ((can_id & CAN_ERR_FLAG) != 0) {
    out.flags |= flag_error;
    out.id = can_id & CAN_ERR_MASK;
    return true;
  }
  if ((can_id & CAN_EFF_FLAG) != 0) {
    out.flags |= flag_extended;
    out.id = can_id & CAN_EFF_MASK;
  } else {
    out.id = can_id & CAN_SFF_MASK;
  }
  if ((can_id & CAN_RTR_FLAG) != 0) out.flags |= flag_remote;
  return true;
}

const char* validate_for_send(const CanFrame& frame, bool fd_enabled) noexcept {
  if (frame.is_error()) {
    if (frame.id > CAN_ERR_MASK) return "error class bits beyond CAN_ERR_MASK";
    if (frame.is_fd()) return "error frames are classic frames";
  } else if (frame.is_extended() ? frame.id > max_extended_id : frame.id > max_standard_id) {
    return frame.is_extended() ? "extended id above 0x1FFFFFFF" : "standard id above 0x7FF";
  }
  if (frame.is_fd()) {
    if (!fd_enabled) return "CAN FD frame on a socket without CAN FD";
    if (frame.is_remote()) return "remote frames do not exist in CAN FD";
    if (!is_valid_fd_len(frame.len)) return "CAN FD length is not one of 0..8, 12, 16, 20, 24, 32, 48, 64";
    if (frame.len8_dlc != 0) return "len8_dlc is for classic frames";
    return nullptr;
  }
  if ((frame.flags & (flag_brs | flag_esi | flag_fdf)) != 0) return "BRS/ESI/FDF flags on a classic frame";
  if (frame.len > max_classic_len) return "classic frame longer than 8 bytes";
  if (frame.len8_dlc != 0 && (frame.len != 8 || frame.len8_dlc < 9 || frame.len8_dlc > 15)) {
    return "len8_dlc must be 9..15 on an 8-byte frame";
  }
  return nullptr;
}

std::size_t to_kernel(const CanFrame& frame, canfd_frame& out) noexcept {
  out = canfd_frame{};
  if (validate_for_send(frame, true) != nullptr) return 0;
  canid_t can_id = frame.id;
  if (frame.is_error()) {
    can_id = (frame.id & CAN_ERR_MASK) | CAN_ERR_FLAG;
  } else if (frame.is_extended()) {
    can_id |= CAN_EFF_FLAG;
  }
  if (frame.is_remote() && !frame.is_error()) can_id |= CAN_RTR_FLAG;
  if (frame.is_fd()) {
    out.can_id = can_id;
    out.len = frame.len;
    // CANFD_FDF mirrors flag_fdf (kernels from 6.2 set it on every FD frame themselves).
    out.flags = (frame.flags & flag_fdf) != 0 ? CANFD_FDF : 0;
    if ((frame.flags & flag_brs) != 0) out.flags |= CANFD_BRS;
    if ((frame.flags & flag_esi) != 0) out.flags |= CANFD_ESI;
    std::memcpy(out.data, frame.data.data(), frame.len);
    return CANFD_MTU;
  }
  can_frame cf{};
  cf.can_id = can_id;
  cf.len = frame.len;
  cf.len8_dlc = frame.len8_dlc;
  if (!frame.is_remote()) std::memcpy(cf.data, frame.data.data(), frame.len);
  std::memcpy(&out, &cf, sizeof cf);  // can_frame is the leading part of canfd_frame's layout
  return CAN_MTU;
}

// --- error frames --------------------------------------------------------------------------

CanErrorInfo decode_error_frame(const CanFrame& frame) noexcept {
  CanErrorInfo info;
  if (!frame.is_error()) return info;
  const auto& d = frame.data;
  info.classes = frame.id & CAN_ERR_MASK;
  if ((info.classes & CAN_ERR_LOSTARB) != 0) info.lost_arbitration_bit = d[0];
  if ((info.classes & CAN_ERR_CRTL) != 0) info.controller = d[1];
  if ((info.classes & CAN_ERR_PROT) != 0) {
    info.protocol_type = d[2];
    info.protocol_location = d[3];
  }
  if ((info.classes & CAN_ERR_TRX) != 0) info.transceiver = d[4];
  if ((info.classes & CAN_ERR_CNT) != 0) {
    info.counters_valid = true;
    info.tx_errors = d[6];
    info.rx_errors = d[7];
  }
  if ((info.classes & CAN_ERR_BUSOFF) != 0) {
    info.state = ControllerState::bus_off;
  } else if ((info.controller & (CAN_ERR_CRTL_RX_PASSIVE | CAN_ERR_CRTL_TX_PASSIVE)) != 0) {
    info.state = ControllerState::passive;
  } else if ((info.controller & (CAN_ERR_CRTL_RX_WARNING | CAN_ERR_CRTL_TX_WARNING)) != 0) {
    info.state = ControllerState::warning;
  } else if ((info.controller & CAN_ERR_CRTL_ACTIVE) != 0 || (info.classes & CAN_ERR_RESTARTED) != 0) {
    info.state = ControllerState::active;
  }
  return info;
}

const char* to_string(ControllerState state) noexcept {
  switch (state) {
    case ControllerState::unknown:
      return "unknown";
    case ControllerState::active:
      return "error-active";
    case ControllerState::warning:
      return "error-warning";
    case ControllerState::passive:
      return "error-passive";
    case ControllerState::bus_off:
      return "bus-off";
  }
  return "?";
}

namespace {

void append_bits(std::string& out, std::uint32_t bits, std::span<const std::pair<std::uint32_t, const char*>> names) {
  bool first = true;
  for (const auto& [bit, name] : names) {
    if ((bits & bit) == 0) continue;
    out += first ? "(" : ",";
    out += name;
    first = false;
  }
  if (!first) out += ")";
}

const char* protocol_location_name(std::uint8_t loc) noexcept {
  switch (loc) {
    case CAN_ERR_PROT_LOC_SOF:
      return "sof";
    case CAN_ERR_PROT_LOC_ID28_21:
    case CAN_ERR_PROT_LOC_ID20_18:
    case CAN_ERR_PROT_LOC_ID17_13:
    case CAN_ERR_PROT_LOC_ID12_05:
    case CAN_ERR_PROT_LOC_ID04_00:
      return "id";
    case CAN_ERR_PROT_LOC_SRTR:
    case CAN_ERR_PROT_LOC_RTR:
      return "rtr";
    case CAN_ERR_PROT_LOC_IDE:
      return "ide";
    case CAN_ERR_PROT_LOC_RES0:
    case CAN_ERR_PROT_LOC_RES1:
      return "reserved";
    case CAN_ERR_PROT_LOC_DLC:
      return "dlc";
    case CAN_ERR_PROT_LOC_DATA:
      return "data";
    case CAN_ERR_PROT_LOC_CRC_SEQ:
    case CAN_ERR_PROT_LOC_CRC_DEL:
      return "crc";
    case CAN_ERR_PROT_LOC_ACK:
    case CAN_ERR_PROT_LOC_ACK_DEL:
      return "ack";
    case CAN_ERR_PROT_LOC_EOF:
      return "eof";
    case CAN_ERR_PROT_LOC_INTERM:
      return "intermission";
    default:
      return "unspecified";
  }
}

}  // namespace

std::string describe(const CanErrorInfo& info) {
  using Names = std::pair<std::uint32_t, const char*>;
  static constexpr Names controller_names[] = {{CAN_ERR_CRTL_RX_OVERFLOW, "rx-overflow"},
                                               {CAN_ERR_CRTL_TX_OVERFLOW, "tx-overflow"},
                                               {CAN_ERR_CRTL_RX_WARNING, "rx-warning"},
                                               {CAN_ERR_CRTL_TX_WARNING, "tx-warning"},
                                               {CAN_ERR_CRTL_RX_PASSIVE, "rx-passive"},
                                               {CAN_ERR_CRTL_TX_PASSIVE, "tx-passive"},
                                               {CAN_ERR_CRTL_ACTIVE, "active"}};
  static constexpr Names protocol_names[] = {{CAN_ERR_PROT_BIT, "bit"},       {CAN_ERR_PROT_FORM, "form"},
                                             {CAN_ERR_PROT_STUFF, "stuff"},   {CAN_ERR_PROT_BIT0, "bit0"},
                                             {CAN_ERR_PROT_BIT1, "bit1"},     {CAN_ERR_PROT_OVERLOAD, "overload"},
                                             {CAN_ERR_PROT_ACTIVE, "active"}, {CAN_ERR_PROT_TX, "tx"}};
  std::string out;
  auto word = [&out](const char* w) {
    if (!out.empty()) out += ' ';
    out += w;
  };
  if ((info.classes & CAN_ERR_TX_TIMEOUT) != 0) word("tx-timeout");
  if ((info.classes & CAN_ERR_LOSTARB) != 0) {
    word("lost-arbitration");
    if (info.lost_arbitration_bit != 0) out += "(bit " + std::to_string(info.lost_arbitration_bit) + ")";
  }
  if ((info.classes & CAN_ERR_CRTL) != 0) {
    word("controller");
    append_bits(out, info.controller, controller_names);
  }
  if ((info.classes & CAN_ERR_PROT) != 0) {
    word("protocol");
    append_bits(out, info.protocol_type, protocol_names);
    out += "@";
    out += protocol_location_name(info.protocol_location);
  }
  if ((info.classes & CAN_ERR_TRX) != 0) word("transceiver");
  if ((info.classes & CAN_ERR_ACK) != 0) word("no-ack");
  if ((info.classes & CAN_ERR_BUSOFF) != 0) word("bus-off");
  if ((info.classes & CAN_ERR_BUSERROR) != 0) word("bus-error");
  if ((info.classes & CAN_ERR_RESTARTED) != 0) word("restarted");
  if (info.counters_valid) {
    word("counters");
    out += " tx=" + std::to_string(info.tx_errors) + " rx=" + std::to_string(info.rx_errors);
  }
  if (out.empty()) out = "no error class";
  return out;
}

}  // namespace dl::can
