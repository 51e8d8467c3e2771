// The UVC camera of uvc_device.hpp served to QEMU's usb-redir device from the host: QEMU then
// puts it on its emulated xHCI controller (`-device qemu-xhci -device usb-redir,chardev=ID`),
// whose PCIe host bridge the virt board's device tree describes, so that libcamera's uvcvideo
// pipeline finds the controller ID it refuses a camera without (README, "A USB camera for
// libcamera"). The program is the usbredir "USB host" side (the role usbredirserver plays for a
// real device), with Debian's libusbredirparser doing the protocol's framing and capabilities:
// it announces the device, answers control packets with UvcDevice::control(), configuration and
// alternate-setting requests directly, and bulk IN packets with the stream's payloads.
//
// Usage: usbredir_camera --socket PATH [--control PATH] [--width 768] [--height 576]
//                        [--interval 2000000] [--hold 0] [--seconds 0] FRAME.pgm...
//   --socket  a Unix socket the program listens on; QEMU connects with
//             -chardev socket,id=ID,path=PATH
//   --control a second Unix socket, for the board driver (board.py --camera-control): one
//             command per line, each answered with one line "ok ..." or "error ...":
//               show NAME  show the frame file NAME (its base name) from the next frame on;
//                          answered once that frame has been sent whole (at once when the
//                          camera is not streaming), so a frame the board captures after the
//                          answer is that one
//               unplug     the device disconnects from QEMU (a USB camera pulled out)
//               plug       it connects again, as at the start
// Exit 0 at the end of --seconds or when QEMU disconnects; 1 with the reason otherwise.
#include <fcntl.h>
#include <poll.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <usbredirparser.h>

#include <deque>
#include <string>

#include "probe_util.hpp"
#include "uvc_device.hpp"

namespace syclop::board {
namespace {

// A bulk IN packet QEMU waits on: its id and the bytes it can take.
struct Pending {
  std::uint64_t id = 0;
  std::size_t length = 0;
};

class RedirCamera {
 public:
  RedirCamera(UvcDevice& device, int fd, std::vector<std::string> names, int controlListener)
      : device_(device), fd_(fd), names_(std::move(names)), controlListener_(controlListener) {}
  RedirCamera(const RedirCamera&) = delete;
  RedirCamera& operator=(const RedirCamera&) = delete;
  ~RedirCamera() {
    if (parser_) usbredirparser_destroy(parser_);
  }

  bool start() {
    parser_ = usbredirparser_create();
    if (!parser_) return fail("usbredirparser_create failed");
    parser_->priv = this;
    parser_->log_func = [](void*, int level, const char* msg) {
      if (level <= usbredirparser_warning) std::fprintf(stderr, "usbredir_camera: %s\n", msg);
    };
    parser_->read_func = [](void* p, std::uint8_t* data, int count) {
      const ssize_t r = ::read(static_cast<RedirCamera*>(p)->fd_, data, std::size_t(count));
      if (r < 0) return errno == EAGAIN ? 0 : -1;
      if (r == 0) static_cast<RedirCamera*>(p)->closed_ = true;
      return r == 0 ? -1 : int(r);
    };
    parser_->write_func = [](void* p, std::uint8_t* data, int count) {
      const ssize_t r = ::write(static_cast<RedirCamera*>(p)->fd_, data, std::size_t(count));
      if (r < 0) return errno == EAGAIN ? 0 : -1;
      return int(r);
    };
    parser_->hello_func = [](void* p, usb_redir_hello_header* h) {
      std::printf("usbredir_camera: peer '%s'\n", h->version);
      static_cast<RedirCamera*>(p)->announce();
    };
    parser_->reset_func = [](void* p) {
      static_cast<RedirCamera*>(p)->device_.reset();
      static_cast<RedirCamera*>(p)->pending_.clear();
    };
    parser_->set_configuration_func = [](void* p, std::uint64_t id,
                                         usb_redir_set_configuration_header* h) {
      usb_redir_configuration_status_header s{usb_redir_success, h->configuration};
      usbredirparser_send_configuration_status(static_cast<RedirCamera*>(p)->parser_, id, &s);
    };
    parser_->get_configuration_func = [](void* p, std::uint64_t id) {
      usb_redir_configuration_status_header s{usb_redir_success, 1};
      usbredirparser_send_configuration_status(static_cast<RedirCamera*>(p)->parser_, id, &s);
    };
    parser_->set_alt_setting_func = [](void* p, std::uint64_t id,
                                       usb_redir_set_alt_setting_header* h) {
      // Each interface has alternate setting 0 only.
      usb_redir_alt_setting_status_header s{
          std::uint8_t(h->alt == 0 ? usb_redir_success : usb_redir_inval), h->interface, 0};
      usbredirparser_send_alt_setting_status(static_cast<RedirCamera*>(p)->parser_, id, &s);
    };
    parser_->get_alt_setting_func = [](void* p, std::uint64_t id,
                                       usb_redir_get_alt_setting_header* h) {
      usb_redir_alt_setting_status_header s{usb_redir_success, h->interface, 0};
      usbredirparser_send_alt_setting_status(static_cast<RedirCamera*>(p)->parser_, id, &s);
    };
    parser_->cancel_data_packet_func = [](void* p, std::uint64_t id) {
      static_cast<RedirCamera*>(p)->cancel(id);
    };
    parser_->control_packet_func = [](void* p, std::uint64_t id, usb_redir_control_packet_header* h,
                                      std::uint8_t* data, int len) {
      static_cast<RedirCamera*>(p)->control(id, *h, data, len);
    };
    parser_->bulk_packet_func = [](void* p, std::uint64_t id, usb_redir_bulk_packet_header* h,
                                   std::uint8_t* data, int len) {
      static_cast<RedirCamera*>(p)->bulk(id, *h, data, len);
    };
    std::uint32_t caps[USB_REDIR_CAPS_SIZE] = {};
    usbredirparser_caps_set_cap(caps, usb_redir_cap_connect_device_version);
    usbredirparser_caps_set_cap(caps, usb_redir_cap_ep_info_max_packet_size);
    usbredirparser_caps_set_cap(caps, usb_redir_cap_64bits_ids);
    usbredirparser_caps_set_cap(caps, usb_redir_cap_32bits_bulk_length);
    char version[] = "syclop usbredir_camera";
    usbredirparser_init(parser_, version, caps, USB_REDIR_CAPS_SIZE, usbredirparser_fl_usb_host);
    return true;
  }

  // Serves QEMU until it disconnects or `deadline` (monotonic ns; 0: forever).
  bool run(std::int64_t deadline) {
    for (;;) {
      const std::int64_t now = monotonicNs();
      if (deadline > 0 && now >= deadline) return true;
      if (device_.streaming() && !pending_.empty() && now >= device_.nextFrameNs()) sendPayloads();
      answerShow();
      std::int64_t wakeNs = deadline > 0 ? deadline : now + 1'000'000'000;
      if (device_.streaming() && !pending_.empty())
        wakeNs = std::min(wakeNs, device_.nextFrameNs());
      pollfd fds[2] = {
          {fd_, short(POLLIN | (usbredirparser_has_data_to_write(parser_) ? POLLOUT : 0)), 0},
          {control_.valid() ? control_.get() : controlListener_, POLLIN, 0}};
      const nfds_t n = fds[1].fd >= 0 ? 2 : 1;
      const int timeoutMs = int(std::max<std::int64_t>(0, wakeNs - now) / 1'000'000) + 1;
      if (::poll(fds, n, timeoutMs) < 0 && errno != EINTR)
        return fail("poll: %s", std::strerror(errno));
      if (n == 2 && (fds[1].revents & (POLLIN | POLLHUP | POLLERR)) && !serveControl())
        return false;
      const pollfd& p = fds[0];
      if ((p.revents & (POLLIN | POLLHUP | POLLERR)) && usbredirparser_do_read(parser_) != 0) {
        if (closed_) {
          std::printf("usbredir_camera: QEMU disconnected after %ld frames\n",
                      device_.framesSent());
          return true;
        }
        return fail("the usbredir stream is broken");
      }
      if (usbredirparser_has_data_to_write(parser_) && usbredirparser_do_write(parser_) < 0)
        return fail("writing to QEMU failed");
    }
  }

 private:
  // The control connection: accepted once, then read a line at a time.
  bool serveControl() {
    if (!control_.valid()) {
      control_ = UniqueFd(::accept4(controlListener_, nullptr, nullptr, SOCK_CLOEXEC));
      if (!control_.valid()) return fail("control accept: %s", std::strerror(errno));
      return true;
    }
    char buf[256];
    const ssize_t r = ::read(control_.get(), buf, sizeof buf);
    if (r <= 0) {  // the driver went away: take the next one
      control_ = UniqueFd();
      controlLine_.clear();
      return true;
    }
    controlLine_.append(buf, std::size_t(r));
    for (std::size_t nl; (nl = controlLine_.find('\n')) != std::string::npos;) {
      const std::string line = controlLine_.substr(0, nl);
      controlLine_.erase(0, nl + 1);
      command(line);
    }
    return true;
  }

  void reply(const std::string& text) {
    std::printf("usbredir_camera: control: %s\n", text.c_str());
    const std::string line = text + "\n";
    [[maybe_unused]] const ssize_t w = ::write(control_.get(), line.data(), line.size());
  }

  void command(const std::string& line) {
    if (line.rfind("show ", 0) == 0) {
      const std::string name = line.substr(5);
      for (std::size_t i = 0; i < names_.size(); ++i) {
        if (names_[i] != name) continue;
        device_.show(i);
        showing_ = i;
        showPending_ = true;
        answerShow();
        return;
      }
      reply("error no frame " + name);
    } else if (line == "unplug") {
      if (!connected_) return reply("error not plugged in");
      usbredirparser_send_device_disconnect(parser_);
      device_.reset();
      pending_.clear();
      connected_ = false;
      reply("ok unplug");
    } else if (line == "plug") {
      if (connected_) return reply("error already plugged in");
      announce();
      reply("ok plug");
    } else {
      reply("error unknown command '" + line + "' (show NAME, unplug, plug)");
    }
  }

  // A pending `show` is answered once its frame has been sent whole, or at once when nothing
  // streams.
  void answerShow() {
    if (!showPending_) return;
    const bool sent = device_.current() == showing_ && device_.currentSentWhole() >= 1;
    if (!sent && device_.streaming()) return;
    showPending_ = false;
    reply("ok show " + names_[showing_] + (sent ? "" : " (not streaming)"));
  }

  // The device as QEMU needs it before the guest enumerates it: its interfaces, its endpoints,
  // then the connect.
  void announce() {
    usb_redir_interface_info_header ii{};
    ii.interface_count = 2;
    ii.interface[0] = kControlInterface;
    ii.interface_class[0] = USB_CLASS_VIDEO;
    ii.interface_subclass[0] = UVC_SC_VIDEOCONTROL;
    ii.interface[1] = kStreamingInterface;
    ii.interface_class[1] = USB_CLASS_VIDEO;
    ii.interface_subclass[1] = UVC_SC_VIDEOSTREAMING;
    usbredirparser_send_interface_info(parser_, &ii);
    // Endpoint slots: 0-15 OUT, 16-31 IN; unused ones are "invalid".
    usb_redir_ep_info_header ep{};
    for (int i = 0; i < 32; ++i) ep.type[i] = usb_redir_type_invalid;
    ep.type[0] = usb_redir_type_control;
    ep.type[16] = usb_redir_type_control;
    ep.max_packet_size[0] = 64;
    ep.max_packet_size[16] = 64;
    const int in = 16 + (kStreamingEndpoint & 0x0f);
    ep.type[in] = usb_redir_type_bulk;
    ep.interface[in] = kStreamingInterface;
    ep.max_packet_size[in] = kBulkMaxPacket;
    usbredirparser_send_ep_info(parser_, &ep);
    usb_redir_device_connect_header dc{};
    dc.speed = usb_redir_speed_high;
    dc.device_class = 0xef;
    dc.device_subclass = 0x02;
    dc.device_protocol = 0x01;
    dc.vendor_id = kVendor;
    dc.product_id = kProduct;
    dc.device_version_bcd = 0x0100;
    usbredirparser_send_device_connect(parser_, &dc);
    connected_ = true;
    std::printf("usbredir_camera: device connected\n");
  }

  void control(std::uint64_t id, usb_redir_control_packet_header h, std::uint8_t* data, int len) {
    usb_ctrlrequest req{};
    req.bRequestType = h.requesttype;
    req.bRequest = h.request;
    req.wValue = htole16(h.value);
    req.wIndex = htole16(h.index);
    req.wLength = htole16(h.length);
    const std::vector<std::uint8_t> out(data, data + (data ? len : 0));
    if (data) usbredirparser_free_packet_data(parser_, data);
    const ControlReply r = device_.control(req, out);
    if (r.stall) {
      h.status = usb_redir_stall;
      h.length = 0;
      usbredirparser_send_control_packet(parser_, id, &h, nullptr, 0);
      return;
    }
    h.status = usb_redir_success;
    if (h.endpoint & 0x80) {
      std::vector<std::uint8_t> in = r.data;
      if (in.size() > h.length) in.resize(h.length);
      h.length = std::uint16_t(in.size());
      usbredirparser_send_control_packet(parser_, id, &h, in.data(), int(in.size()));
    } else {
      h.length = std::uint16_t(r.taken);
      usbredirparser_send_control_packet(parser_, id, &h, nullptr, 0);
    }
  }

  void bulk(std::uint64_t id, usb_redir_bulk_packet_header h, std::uint8_t* data, int) {
    if (data) usbredirparser_free_packet_data(parser_, data);
    const std::size_t length = std::size_t(h.length) | std::size_t(h.length_high) << 16;
    if (h.endpoint != kStreamingEndpoint || length <= 2) {
      h.status = usb_redir_stall;
      h.length = 0;
      h.length_high = 0;
      usbredirparser_send_bulk_packet(parser_, id, &h, nullptr, 0);
      return;
    }
    if (firstTransfer_) {
      std::printf("usbredir_camera: bulk transfers of %zu bytes\n", length);
      firstTransfer_ = false;
    }
    pending_.push_back({id, length});
  }

  void cancel(std::uint64_t id) {
    for (auto it = pending_.begin(); it != pending_.end(); ++it) {
      if (it->id != id) continue;
      pending_.erase(it);
      usb_redir_bulk_packet_header h{};
      h.endpoint = kStreamingEndpoint;
      h.status = usb_redir_cancelled;
      usbredirparser_send_bulk_packet(parser_, id, &h, nullptr, 0);
      return;
    }
  }

  void sendPayloads() {
    while (!pending_.empty()) {
      const Pending p = pending_.front();
      pending_.pop_front();
      const bool last = device_.payload(p.length, payload_);
      usb_redir_bulk_packet_header h{};
      h.endpoint = kStreamingEndpoint;
      h.status = usb_redir_success;
      h.length = std::uint16_t(payload_.size() & 0xffff);
      h.length_high = std::uint16_t(payload_.size() >> 16);
      usbredirparser_send_bulk_packet(parser_, p.id, &h, payload_.data(), int(payload_.size()));
      if (last) return;
    }
  }

  UvcDevice& device_;
  int fd_;
  usbredirparser* parser_ = nullptr;
  std::deque<Pending> pending_;
  std::vector<std::uint8_t> payload_;
  bool closed_ = false;
  bool firstTransfer_ = true;
  bool connected_ = false;
  std::vector<std::string> names_;  // the frame files' base names, in order
  int controlListener_;             // -1 without --control
  UniqueFd control_;
  std::string controlLine_;
  std::size_t showing_ = 0;
  bool showPending_ = false;
};

}  // namespace
}  // namespace syclop::board

int main(int argc, char** argv) {
  using namespace syclop::board;
  std::setvbuf(stdout, nullptr, _IOLBF, 0);
  int first = 1;
  while (first + 1 < argc && argv[first][0] == '-') first += 2;
  Options opt(first, argv, 1);
  Camera cam;
  const std::string path = opt.text("--socket", "");
  const std::string controlPath = opt.text("--control", "");
  cam.width = unsigned(opt.number("--width", 768));
  cam.height = unsigned(opt.number("--height", 576));
  cam.interval = std::uint32_t(opt.number("--interval", 2'000'000));
  const long hold = opt.number("--hold", 0);
  const long seconds = opt.number("--seconds", 0);
  if (!opt.ok(
          {"--socket", "--control", "--width", "--height", "--interval", "--hold", "--seconds"}))
    return 2;
  if (path.empty() || first >= argc)
    return fail("usage: usbredir_camera --socket PATH [options] FRAME.pgm..."), 2;
  std::vector<std::vector<std::uint8_t>> frames;
  std::vector<std::string> names;
  for (int i = first; i < argc; ++i) {
    std::vector<std::uint8_t> grey;
    if (!readPgm(argv[i], cam.width, cam.height, grey)) return 1;
    frames.push_back(std::move(grey));
    const std::string file = argv[i];
    names.push_back(file.substr(file.find_last_of('/') + 1));
  }
  // listen(PATH): a listening Unix socket, or an invalid fd with the reason printed.
  const auto listenOn = [](const std::string& where) {
    UniqueFd listener(::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0));
    sockaddr_un addr{};
    addr.sun_family = AF_UNIX;
    if (where.size() >= sizeof addr.sun_path) return fail("socket path too long"), UniqueFd();
    std::memcpy(addr.sun_path, where.c_str(), where.size() + 1);
    ::unlink(where.c_str());
    if (!listener.valid() ||
        ::bind(listener.get(), reinterpret_cast<sockaddr*>(&addr), sizeof addr) ||
        ::listen(listener.get(), 1))
      return fail("cannot listen on %s: %s", where.c_str(), std::strerror(errno)), UniqueFd();
    std::printf("usbredir_camera: listening on %s\n", where.c_str());
    return listener;
  };
  UniqueFd control;
  if (!controlPath.empty() && !(control = listenOn(controlPath)).valid()) return 1;
  UniqueFd listener = listenOn(path);
  if (!listener.valid()) return 1;
  UniqueFd conn(::accept4(listener.get(), nullptr, nullptr, SOCK_CLOEXEC | SOCK_NONBLOCK));
  if (!conn.valid()) return fail("accept: %s", std::strerror(errno)), 1;
  UvcDevice device(cam, frames, hold, "usbredir_camera");
  RedirCamera camera(device, conn.get(), names, control.valid() ? control.get() : -1);
  if (!camera.start()) return 1;
  const std::int64_t deadline = seconds > 0 ? monotonicNs() + seconds * 1'000'000'000LL : 0;
  return camera.run(deadline) ? 0 : 1;
}
