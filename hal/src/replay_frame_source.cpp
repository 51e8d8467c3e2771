// Replay of recorded frames: everything read at create(), played by the clock with camera-like
// sequence numbers and time stamps (see the header for how file names become frame numbers).
#include "syclop/hal/replay_frame_source.hpp"

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <system_error>

#include "syclop/formats/image_io.hpp"

namespace syclop {

namespace {

bool isFrameFile(const std::filesystem::path& p) {
  std::string ext = p.extension().string();
  for (char& c : ext) c = char(std::tolower(static_cast<unsigned char>(c)));
  return ext == ".pgm" || ext == ".png";
}

// The last run of digits in the file's stem ("table4_frame_012" -> 12), if any.
bool frameNumber(const std::filesystem::path& p, std::uint32_t* number) {
  const std::string stem = p.stem().string();
  std::size_t end = stem.size();
  while (end > 0 && !std::isdigit(static_cast<unsigned char>(stem[end - 1]))) --end;
  std::size_t begin = end;
  while (begin > 0 && std::isdigit(static_cast<unsigned char>(stem[begin - 1]))) --begin;
  if (begin == end || end - begin > 9) return false;
  *number = std::uint32_t(std::stoul(stem.substr(begin, end - begin)));
  return true;
}

}  // namespace

Result<std::unique_ptr<ReplayFrameSource>> ReplayFrameSource::create(const ReplayOptions& options,
                                                                     Clock& clock) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (!fs::is_directory(options.dir, ec))
    return Error{options.dir + ": not a folder of recorded frames"};
  std::vector<fs::path> files;
  for (const fs::directory_entry& e : fs::directory_iterator(options.dir, ec))
    if (e.is_regular_file(ec) && isFrameFile(e.path())) files.push_back(e.path());
  if (ec) return Error{options.dir + ": " + ec.message()};
  if (files.empty()) return Error{options.dir + ": no .pgm or .png frames"};
  std::sort(files.begin(), files.end());

  // Numbers from the names when every name has a distinct one (played in number order, so
  // "f9" comes before "f10"), else the position in name order.
  std::vector<ReplayEntry> entries(files.size());
  bool numbered = true;
  for (std::size_t i = 0; i < files.size() && numbered; ++i)
    numbered = frameNumber(files[i], &entries[i].number);
  if (numbered) {
    std::vector<std::size_t> order(files.size());
    for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
    std::sort(order.begin(), order.end(),
              [&](std::size_t a, std::size_t b) { return entries[a].number < entries[b].number; });
    std::vector<fs::path> sortedFiles;
    std::vector<ReplayEntry> sortedEntries(files.size());
    for (std::size_t i = 0; i < order.size(); ++i) {
      sortedFiles.push_back(files[order[i]]);
      sortedEntries[i].number = entries[order[i]].number;
      if (i > 0 && sortedEntries[i].number == sortedEntries[i - 1].number) numbered = false;
    }
    files = std::move(sortedFiles);
    entries = std::move(sortedEntries);
  }
  if (!numbered) std::sort(files.begin(), files.end());
  // With the frame size known, a frame of another size is refused from its header, before its
  // pixels are decoded.
  ImageSize expected;
  if (options.width > 0 && options.height > 0) expected = {options.width, options.height};
  for (std::size_t i = 0; i < files.size(); ++i) {
    if (!numbered) entries[i].number = std::uint32_t(i);
    Result<Image> img = readImage(files[i].string(), expected);
    if (img)
      entries[i].image = std::move(*img);
    else
      entries[i].error = img.error().message;
  }
  return fromEntries(std::move(entries), options, clock);
}

Result<std::unique_ptr<ReplayFrameSource>> ReplayFrameSource::fromEntries(
    std::vector<ReplayEntry> entries, const ReplayOptions& options, Clock& clock) {
  if (entries.empty()) return Error{options.dir + ": no frames to replay"};
  if (!(options.rateHz >= 0) || options.rateHz > 100000)
    return Error{options.dir + ": replay rate " + std::to_string(options.rateHz) +
                 " Hz out of range (0..100000)"};
  ReplayOptions o = options;
  if (o.width <= 0 || o.height <= 0) {
    const auto good = std::find_if(entries.begin(), entries.end(),
                                   [](const ReplayEntry& e) { return e.error.empty(); });
    if (good == entries.end())
      return Error{options.dir + ": no readable frame (first: " + entries.front().error + ")"};
    o.width = good->image.width();
    o.height = good->image.height();
  }
  for (std::size_t i = 0; i < entries.size(); ++i) {
    ReplayEntry& e = entries[i];
    if (i > 0 && e.number <= entries[i - 1].number)
      return Error{options.dir + ": frame numbers must increase (" + std::to_string(e.number) +
                   " after " + std::to_string(entries[i - 1].number) + ")"};
    if (e.error.empty() && (e.image.width() != o.width || e.image.height() != o.height)) {
      e.error = options.dir + ": frame " + std::to_string(e.number) + " is " +
                std::to_string(e.image.width()) + "x" + std::to_string(e.image.height()) +
                ", expected " + std::to_string(o.width) + "x" + std::to_string(o.height);
      e.image = Image();
    }
  }
  return std::unique_ptr<ReplayFrameSource>(new ReplayFrameSource(std::move(entries), o, clock));
}

ReplayFrameSource::ReplayFrameSource(std::vector<ReplayEntry> entries, const ReplayOptions& options,
                                     Clock& clock)
    : entries_(std::move(entries)),
      clock_(clock),
      periodNs_(options.rateHz > 0 ? MonoNs(double(kNsPerSecond) / options.rateHz) : 0),
      loop_(options.loop || options.frames > 0),
      maxFrames_(options.frames),
      width_(options.width),
      height_(options.height) {
  span_ = entries_.back().number - entries_.front().number + 1;
}

MonoNs ReplayFrameSource::captureTime(std::size_t index, std::uint64_t round) const {
  const std::uint64_t k = round * span_ + (entries_[index].number - entries_.front().number);
  return startNs_ + MonoNs(k) * periodNs_;
}

FrameStatus ReplayFrameSource::acquire(MonoNs deadline, Frame* frame) {
  if (maxFrames_ > 0 && playedFrames_ >= maxFrames_) return FrameStatus::kEnd;
  if (next_ >= entries_.size()) {
    if (!loop_) return FrameStatus::kEnd;
    next_ = 0;
    ++round_;
  }
  if (!started_) {
    started_ = true;
    startNs_ = clock_.now();
  }
  const MonoNs t = periodNs_ > 0 ? captureTime(next_, round_) : clock_.now();
  if (t > deadline) {
    clock_.sleepUntil(deadline);
    return FrameStatus::kTimeout;
  }
  clock_.sleepUntil(t);

  const std::size_t index = next_++;
  ++playedFrames_;
  const ReplayEntry& e = entries_[index];
  const std::uint64_t seq = round_ * span_ + (e.number - entries_.front().number);
  if (played_ && seq > lastSeq_ + 1) counters_.gaps += seq - lastSeq_ - 1;
  played_ = true;
  lastSeq_ = seq;
  frame->seq = std::uint32_t(seq);
  frame->captureNs = periodNs_ > 0 ? t : clock_.now();
  frame->slot = int(index);
  if (!e.error.empty()) {
    ++counters_.corrupt;
    lastError_ = e.error.c_str();
    frame->image = {};
    return FrameStatus::kCorrupt;
  }
  frame->image = e.image.view();
  ++counters_.frames;
  return FrameStatus::kFrame;
}

void ReplayFrameSource::release(const Frame&) {
  // Nothing to recycle: the frames stay in memory for the whole run.
}

bool ReplayFrameSource::pending() {
  if (periodNs_ == 0 || !started_) return false;
  if (maxFrames_ > 0 && playedFrames_ >= maxFrames_) return false;
  std::size_t next = next_;
  std::uint64_t round = round_;
  if (next >= entries_.size()) {
    if (!loop_) return false;
    next = 0;
    ++round;
  }
  return captureTime(next, round) <= clock_.now();
}

}  // namespace syclop
