// SPDX-License-Identifier: Apache-2.0
// kiln-movie-ffmpeg.so: movies through FFmpeg, the module movie.cpp loads
// on first use. FFmpeg 5.1 send/receive API; see dependencies.md section 6
// for the pitfalls handled here (packet durations, time bases, BT.709
// tagging, global headers).
#include "movie_module.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <mutex>
#include <set>
#include <string>
#include <system_error>

#include <fmt/format.h>
#include <unistd.h>

extern "C" {
#include <libavcodec/avcodec.h>
#include <libavformat/avformat.h>
#include <libavutil/imgutils.h>
#include <libavutil/opt.h>
#include <libswscale/swscale.h>
}

#include "kiln/core/atomic_file.h"
#include "kiln/core/error.h"

namespace kiln::formats::ffmpeg {
namespace {

namespace fs = std::filesystem;

std::string averror(int code) {
  char text[AV_ERROR_MAX_STRING_SIZE] = {};
  av_strerror(code, text, sizeof text);
  return text;
}

void quietLibraries() {
  static std::once_flag once;
  std::call_once(once, [] {
    av_log_set_level(AV_LOG_ERROR);
    setenv("SVT_LOG", "1", 0);  // libsvtav1 prints banners otherwise
  });
}

std::string extensionOf(const fs::path& path) {
  std::string ext = path.extension().string();
  if (!ext.empty()) ext.erase(0, 1);
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return ext;
}

// Which muxer a file name asks for.
const char* muxerFor(const fs::path& path) {
  const std::string ext = extensionOf(path);
  if (ext == "webm") return "webm";
  if (ext == "mp4") return "mp4";
  if (ext == "mkv") return "matroska";
  throw InvalidArgument(fmt::format("{}: unknown movie container '.{}'; expected .webm, .mp4 or .mkv", path.string(), ext));
}

std::string defaultCodec(const fs::path& path, const MovieOptions& o) {
  if (o.lossless) return "ffv1";
  const std::string ext = extensionOf(path);
  if (o.chroma == ChromaFormat::Rgb && ext != "webm") return "libx264rgb";
  if (ext == "webm") return "libvpx-vp9";
  if (ext == "mp4") return "libx264";
  return "ffv1";
}

bool allowedIn(const std::string& container, const std::string& codec) {
  if (container == "webm") return codec == "libvpx-vp9" || codec == "libvpx" || codec == "libaom-av1" || codec == "libsvtav1";
  if (container == "mp4")
    return codec == "libx264" || codec == "libx264rgb" || codec == "libx265" || codec == "libaom-av1" || codec == "libsvtav1";
  return true;  // matroska takes them all
}

AVPixelFormat pixelFormatFor(const std::string& codec, const MovieOptions& o, const fs::path& path) {
  if (codec == "ffv1") return AV_PIX_FMT_BGR0;  // lossless RGB
  if (codec == "libx264rgb") return AV_PIX_FMT_RGB24;
  switch (o.chroma) {
    case ChromaFormat::Yuv420: return AV_PIX_FMT_YUV420P;
    case ChromaFormat::Yuv444: return AV_PIX_FMT_YUV444P;
    case ChromaFormat::Rgb:
      if (codec == "libvpx-vp9" || codec == "libaom-av1") return AV_PIX_FMT_GBRP;
      throw InvalidArgument(fmt::format("{}: codec {} cannot store RGB; use libx264rgb (.mp4/.mkv), libvpx-vp9 or --lossless",
                                        path.string(), codec));
  }
  return AV_PIX_FMT_YUV420P;
}

bool isRgb(AVPixelFormat f) { return f == AV_PIX_FMT_BGR0 || f == AV_PIX_FMT_RGB24 || f == AV_PIX_FMT_GBRP; }

// Encoder options from the portable ones: crf/bitrate and a speed preset.
void codecOptions(const std::string& codec, const MovieOptions& o, AVCodecContext* ctx, AVDictionary** opts) {
  const std::string& p = o.preset;
  const int speed = p == "ultrafast" || p == "superfast" || p == "veryfast" ? 0
                    : p == "faster" || p == "fast"                          ? 1
                    : p == "medium"                                         ? 2
                                                                            : 3;  // slow and slower
  const auto setInt = [&](const char* key, long long value) { av_dict_set_int(opts, key, value, 0); };
  if (o.bitRate > 0) ctx->bit_rate = o.bitRate;
  if (codec == "libx264" || codec == "libx264rgb" || codec == "libx265") {
    av_dict_set(opts, "preset", p.c_str(), 0);
    if (o.bitRate <= 0) setInt("crf", o.crf >= 0 ? o.crf : (codec == "libx265" ? 28 : 23));
    if (codec == "libx265") av_dict_set(opts, "x265-params", "log-level=error", 0);
    ctx->max_b_frames = 0;  // segments then concatenate with monotonic timestamps
  } else if (codec == "libvpx-vp9" || codec == "libvpx") {
    if (o.bitRate <= 0) {
      setInt("crf", o.crf >= 0 ? o.crf : 32);
      ctx->bit_rate = 0;  // constant quality
    }
    av_dict_set(opts, "deadline", speed == 0 ? "realtime" : "good", 0);
    setInt("cpu-used", speed == 0 ? 8 : speed == 1 ? 5 : speed == 2 ? 3 : 1);
    setInt("row-mt", 1);
  } else if (codec == "libsvtav1") {
    if (o.bitRate <= 0) setInt("crf", o.crf >= 0 ? o.crf : 35);
    setInt("preset", speed == 0 ? 12 : speed == 1 ? 10 : speed == 2 ? 8 : 5);
  } else if (codec == "libaom-av1") {
    if (o.bitRate <= 0) setInt("crf", o.crf >= 0 ? o.crf : 35);
    setInt("cpu-used", speed == 0 ? 8 : speed == 1 ? 6 : speed == 2 ? 4 : 2);
    setInt("row-mt", 1);
  } else if (codec == "ffv1") {
    setInt("level", 3);
    setInt("slicecrc", 1);
  }
}

// Output size: fit within (W, H) keeping the aspect, even sides for 4:2:0.
void fitSize(int w, int h, const MovieOptions& o, bool even, int& outW, int& outH) {
  double scale = 1;
  if (o.fitWidth > 0 && o.fitHeight > 0) scale = std::min(static_cast<double>(o.fitWidth) / w, static_cast<double>(o.fitHeight) / h);
  outW = std::max(2, static_cast<int>(std::floor(w * scale)));
  outH = std::max(2, static_cast<int>(std::floor(h * scale)));
  if (even) outW &= ~1, outH &= ~1;
}

}  // namespace

struct FfmpegEncoder::State {
  fs::path path, temporary;
  std::unique_ptr<AtomicFile> file;  // published by finish(); otherwise its temporary is removed
  MovieOptions options;
  std::string codecName;
  AVFormatContext* format = nullptr;
  AVCodecContext* codec = nullptr;
  AVStream* stream = nullptr;
  SwsContext* scaler = nullptr;
  AVFrame* frame = nullptr;
  AVPacket* packet = nullptr;
  std::vector<std::uint8_t> rgb;  // the composited source frame, RGB24
  int sourceWidth = 0, sourceHeight = 0;
  int frames = 0;
  bool opened = false, finished = false;

  [[noreturn]] void fail(const std::string& what) const { throw IoError(fmt::format("{}: {}", path.string(), what)); }

  void open(int width, int height) {
    sourceWidth = width;
    sourceHeight = height;
    const char* muxer = muxerFor(path);
    codecName = options.codec.empty() ? defaultCodec(path, options) : options.codec;
    if (options.lossless && codecName != "ffv1")
      throw InvalidArgument(fmt::format("{}: --lossless uses ffv1, not {}", path.string(), codecName));
    const AVCodec* encoder = avcodec_find_encoder_by_name(codecName.c_str());
    if (!encoder) {
      std::string known;
      for (const std::string& c : availableMovieCodecs()) known += (known.empty() ? "" : ", ") + c;
      throw InvalidArgument(fmt::format("{}: codec '{}' is not in this libavcodec; available: {}", path.string(),
                                        codecName, known));
    }
    if (!allowedIn(muxer, codecName))
      throw InvalidArgument(fmt::format("{}: a .{} file cannot hold {}; use .mkv or another codec", path.string(),
                                        extensionOf(path), codecName));
    const AVPixelFormat pixelFormat = pixelFormatFor(codecName, options, path);
    int outW, outH;
    fitSize(width, height, options, pixelFormat == AV_PIX_FMT_YUV420P, outW, outH);

    if (avformat_alloc_output_context2(&format, nullptr, muxer, nullptr) < 0 || !format)
      fail("cannot create the movie container");
    file = std::make_unique<AtomicFile>(path);
    temporary = file->temporaryPath();
    format->url = av_strdup(temporary.c_str());  // mp4's faststart pass reopens the file by name
    stream = avformat_new_stream(format, nullptr);
    codec = avcodec_alloc_context3(encoder);
    if (!stream || !codec) fail("out of memory");
    codec->width = outW;
    codec->height = outH;
    codec->time_base = {1, options.framesPerSecond};
    codec->framerate = {options.framesPerSecond, 1};
    codec->pix_fmt = pixelFormat;
    codec->gop_size = std::max(1, options.framesPerSecond * 2);
    codec->thread_count = options.threads;
    codec->color_primaries = AVCOL_PRI_BT709;
    codec->color_trc = AVCOL_TRC_IEC61966_2_1;  // frames are display (sRGB-like) values
    codec->colorspace = isRgb(pixelFormat) ? AVCOL_SPC_RGB : AVCOL_SPC_BT709;
    codec->color_range = isRgb(pixelFormat) ? AVCOL_RANGE_JPEG : AVCOL_RANGE_MPEG;
    if (format->oformat->flags & AVFMT_GLOBALHEADER) codec->flags |= AV_CODEC_FLAG_GLOBAL_HEADER;
    AVDictionary* opts = nullptr;
    codecOptions(codecName, options, codec, &opts);
    const int rc = avcodec_open2(codec, encoder, &opts);
    av_dict_free(&opts);
    if (rc < 0) fail(fmt::format("cannot open encoder {} at {}x{}: {}", codecName, outW, outH, averror(rc)));
    if (avcodec_parameters_from_context(stream->codecpar, codec) < 0) fail("cannot copy codec parameters");
    stream->time_base = codec->time_base;
    stream->avg_frame_rate = {options.framesPerSecond, 1};

    const int io = avio_open(&format->pb, temporary.c_str(), AVIO_FLAG_WRITE);
    if (io < 0) fail(fmt::format("cannot open for writing: {}", averror(io)));
    opened = true;
    AVDictionary* muxOpts = nullptr;
    if (std::string(muxer) == "mp4") av_dict_set(&muxOpts, "movflags", "+faststart", 0);
    const int header = avformat_write_header(format, &muxOpts);
    av_dict_free(&muxOpts);
    if (header < 0) fail(fmt::format("cannot write the container header: {}", averror(header)));

    frame = av_frame_alloc();
    packet = av_packet_alloc();
    if (!frame || !packet) fail("out of memory");
    frame->format = pixelFormat;
    frame->width = outW;
    frame->height = outH;
    frame->color_range = codec->color_range;
    frame->colorspace = codec->colorspace;
    if (av_frame_get_buffer(frame, 0) < 0) fail("out of memory for a frame");
    scaler = sws_getContext(width, height, AV_PIX_FMT_RGB24, outW, outH, pixelFormat, SWS_BICUBIC | SWS_ACCURATE_RND,
                            nullptr, nullptr, nullptr);
    if (!scaler) fail("swscale cannot convert RGB24 to the encoder's format");
    const int* bt709 = sws_getCoefficients(SWS_CS_ITU709);
    // Source: full-range RGB; destination: limited-range BT.709 YUV (or full-range RGB).
    sws_setColorspaceDetails(scaler, bt709, 1, bt709, isRgb(pixelFormat) ? 1 : 0, 0, 1 << 16, 1 << 16);
    rgb.resize(static_cast<std::size_t>(width) * height * 3);
  }

  void drain(bool flushing) {
    for (;;) {
      const int rc = avcodec_receive_packet(codec, packet);
      if (rc == AVERROR(EAGAIN) || (flushing && rc == AVERROR_EOF)) return;
      if (rc < 0) fail(fmt::format("encoder failed: {}", averror(rc)));
      if (packet->duration == 0) packet->duration = 1;  // else the last frame's duration is lost
      av_packet_rescale_ts(packet, codec->time_base, stream->time_base);
      packet->stream_index = stream->index;
      const int w = av_interleaved_write_frame(format, packet);
      if (w < 0) fail(fmt::format("cannot write a packet: {}", averror(w)));
    }
  }

  void cleanup() {
    if (scaler) sws_freeContext(scaler), scaler = nullptr;
    if (frame) av_frame_free(&frame);
    if (packet) av_packet_free(&packet);
    if (codec) avcodec_free_context(&codec);
    if (format) {
      if (format->pb) avio_closep(&format->pb);
      avformat_free_context(format);
      format = nullptr;
    }
  }
};

FfmpegEncoder::FfmpegEncoder(fs::path path, MovieOptions options) : state_(std::make_unique<State>()) {
  quietLibraries();
  if (options.framesPerSecond < 1 || options.framesPerSecond > 1000)
    throw InvalidArgument(fmt::format("{}: {} frames per second; expected 1..1000", path.string(), options.framesPerSecond));
  if (options.crf < -1 || options.crf > 63)
    throw InvalidArgument(fmt::format("{}: crf {}; expected 0..63 (-1: the codec's default)", path.string(), options.crf));
  static const std::set<std::string> presets{"ultrafast", "superfast", "veryfast", "faster", "fast",
                                             "medium",    "slow",      "slower",   "veryslow"};
  if (!presets.count(options.preset))
    throw InvalidArgument(fmt::format("{}: preset '{}'; expected ultrafast, superfast, veryfast, faster, fast, medium, "
                                      "slow, slower or veryslow", path.string(), options.preset));
  if (options.fitWidth < 0 || options.fitHeight < 0 || (options.fitWidth > 0) != (options.fitHeight > 0) ||
      (options.fitWidth > 0 && (options.fitWidth < 2 || options.fitHeight < 2)))
    throw InvalidArgument(fmt::format("{}: fit {}x{}; expected W, H >= 2 (or 0x0: the frame's size)", path.string(),
                                      options.fitWidth, options.fitHeight));
  for (const float c : {options.background.r, options.background.g, options.background.b})
    if (!(c >= 0 && c <= 1))
      throw InvalidArgument(fmt::format("{}: background ({}, {}, {}); expected R, G, B in 0..1", path.string(),
                                        options.background.r, options.background.g, options.background.b));
  if (options.threads < 0)
    throw InvalidArgument(fmt::format("{}: {} encoder threads; expected 0 (automatic) or more", path.string(), options.threads));
  if (options.background.a < 1)
    throw InvalidArgument(fmt::format("{}: movie background must be opaque (alpha 1)", path.string()));
  muxerFor(path);  // fail early on an unknown container
  state_->path = std::move(path);
  state_->options = std::move(options);
}

FfmpegEncoder::~FfmpegEncoder() {
  State& s = *state_;
  s.cleanup();  // an unfinished movie's temporary goes with its AtomicFile
}

void FfmpegEncoder::addFrame(const RgbaImage& image) {
  State& s = *state_;
  if (s.finished) throw InvalidArgument(fmt::format("{}: the movie is finished; no more frames", s.path.string()));
  if (image.width < 2 || image.height < 2)
    throw InvalidArgument(fmt::format("{}: frame {} is {}x{}; expected at least 2x2", s.path.string(), s.frames,
                                      image.width, image.height));
  if (!s.opened) s.open(image.width, image.height);
  if (image.width != s.sourceWidth || image.height != s.sourceHeight)
    throw InvalidArgument(fmt::format("{}: frame {} is {}x{}; the movie's frames are {}x{}", s.path.string(), s.frames,
                                      image.width, image.height, s.sourceWidth, s.sourceHeight));
  // Composite over the opaque background, to 8-bit RGB.
  const PremultipliedRgba bg = s.options.background;
  const auto byte = [](float v) {
    if (!(v > 0)) return std::uint8_t{0};
    return static_cast<std::uint8_t>(std::min(v, 1.0f) * 255.0f + 0.5f);
  };
  const auto count = static_cast<std::ptrdiff_t>(image.pixels.size());
#pragma omp parallel for schedule(static)
  for (std::ptrdiff_t i = 0; i < count; ++i) {
    const PremultipliedRgba p = over(image.pixels[static_cast<std::size_t>(i)], bg);
    s.rgb[3 * i] = byte(p.r), s.rgb[3 * i + 1] = byte(p.g), s.rgb[3 * i + 2] = byte(p.b);
  }
  if (av_frame_make_writable(s.frame) < 0) s.fail("cannot reuse the frame buffer");
  const std::uint8_t* src[1] = {s.rgb.data()};
  const int stride[1] = {3 * image.width};
  sws_scale(s.scaler, src, stride, 0, image.height, s.frame->data, s.frame->linesize);
  s.frame->pts = s.frames;
  const int rc = avcodec_send_frame(s.codec, s.frame);
  if (rc < 0) s.fail(fmt::format("encoder refused frame {}: {}", s.frames, averror(rc)));
  s.drain(false);
  ++s.frames;
}

void FfmpegEncoder::finish() {
  State& s = *state_;
  if (s.finished) return;
  if (!s.opened) throw InvalidArgument(fmt::format("{}: no frames; nothing was written", s.path.string()));
  avcodec_send_frame(s.codec, nullptr);
  s.drain(true);
  const int rc = av_write_trailer(s.format);
  if (rc < 0) s.fail(fmt::format("cannot write the container trailer: {}", averror(rc)));
  if (avio_closep(&s.format->pb) < 0) s.fail("cannot close the file");
  s.file->commit();
  s.finished = true;
}

int FfmpegEncoder::frames() const { return state_->frames; }
int FfmpegEncoder::width() const { return state_->codec ? state_->codec->width : 0; }
int FfmpegEncoder::height() const { return state_->codec ? state_->codec->height : 0; }
std::string FfmpegEncoder::codecName() const { return state_->codecName; }

// ---- decoding ----------------------------------------------------------------

namespace {

struct InputFile {
  AVFormatContext* format = nullptr;
  explicit InputFile(const fs::path& path) {
    quietLibraries();
    const int rc = avformat_open_input(&format, path.c_str(), nullptr, nullptr);
    if (rc < 0) throw IoError(fmt::format("{}: cannot open movie: {}", path.string(), averror(rc)));
    if (avformat_find_stream_info(format, nullptr) < 0)
      throw FormatError(fmt::format("{}: cannot read the streams of the movie", path.string()));
  }
  ~InputFile() { avformat_close_input(&format); }
  int videoStream(const fs::path& path) const {
    const int index = av_find_best_stream(format, AVMEDIA_TYPE_VIDEO, -1, -1, nullptr, 0);
    if (index < 0) throw FormatError(fmt::format("{}: no video stream", path.string()));
    return index;
  }
};

}  // namespace

DecodedMovie decodeMovie(const fs::path& path) {
  InputFile in(path);
  const int index = in.videoStream(path);
  AVStream* stream = in.format->streams[index];
  const AVCodec* decoder = avcodec_find_decoder(stream->codecpar->codec_id);
  if (!decoder) throw FormatError(fmt::format("{}: no decoder for its codec", path.string()));
  std::unique_ptr<AVCodecContext, void (*)(AVCodecContext*)> ctx(avcodec_alloc_context3(decoder),
                                                                  [](AVCodecContext* c) { avcodec_free_context(&c); });
  avcodec_parameters_to_context(ctx.get(), stream->codecpar);
  ctx->thread_count = 0;
  if (avcodec_open2(ctx.get(), decoder, nullptr) < 0) throw FormatError(fmt::format("{}: cannot open decoder", path.string()));

  DecodedMovie movie;
  movie.width = stream->codecpar->width;
  movie.height = stream->codecpar->height;
  movie.codec = decoder->name;
  movie.framesPerSecond = av_q2d(stream->avg_frame_rate);
  if (in.format->duration > 0) movie.durationSeconds = static_cast<double>(in.format->duration) / AV_TIME_BASE;
  AVPacket* packet = av_packet_alloc();
  AVFrame* frame = av_frame_alloc();
  SwsContext* scaler = nullptr;
  std::vector<std::uint8_t> rgb(static_cast<std::size_t>(movie.width) * movie.height * 3);
  const auto receive = [&] {
    while (avcodec_receive_frame(ctx.get(), frame) == 0) {
      const auto pf = static_cast<AVPixelFormat>(frame->format);
      scaler = sws_getCachedContext(scaler, frame->width, frame->height, pf, movie.width, movie.height, AV_PIX_FMT_RGB24,
                                    SWS_BICUBIC | SWS_ACCURATE_RND, nullptr, nullptr, nullptr);
      const int* bt709 = sws_getCoefficients(SWS_CS_ITU709);
      const bool rgbInput = frame->colorspace == AVCOL_SPC_RGB || pf == AV_PIX_FMT_BGR0 || pf == AV_PIX_FMT_RGB24 ||
                            pf == AV_PIX_FMT_GBRP;
      sws_setColorspaceDetails(scaler, bt709, rgbInput || frame->color_range == AVCOL_RANGE_JPEG ? 1 : 0, bt709, 1, 0,
                               1 << 16, 1 << 16);
      std::uint8_t* dst[1] = {rgb.data()};
      const int stride[1] = {3 * movie.width};
      sws_scale(scaler, frame->data, frame->linesize, 0, frame->height, dst, stride);
      RgbaImage image(movie.width, movie.height);
      for (std::size_t i = 0; i < image.pixels.size(); ++i)
        image.pixels[i] = {rgb[3 * i] / 255.0f, rgb[3 * i + 1] / 255.0f, rgb[3 * i + 2] / 255.0f, 1.0f};
      movie.frames.push_back(std::move(image));
    }
  };
  while (av_read_frame(in.format, packet) >= 0) {
    if (packet->stream_index == index && avcodec_send_packet(ctx.get(), packet) >= 0) receive();
    av_packet_unref(packet);
  }
  avcodec_send_packet(ctx.get(), nullptr);
  receive();
  sws_freeContext(scaler);
  av_frame_free(&frame);
  av_packet_free(&packet);
  return movie;
}

// ---- concatenation -------------------------------------------------------------

void concatMovies(const std::vector<fs::path>& segments, const fs::path& output) {
  quietLibraries();
  if (segments.empty()) throw InvalidArgument(fmt::format("{}: no segments to join", output.string()));
  const char* muxer = muxerFor(output);
  AVFormatContext* out = nullptr;
  if (avformat_alloc_output_context2(&out, nullptr, muxer, nullptr) < 0 || !out)
    throw IoError(fmt::format("{}: cannot create the movie container", output.string()));
  std::unique_ptr<AVFormatContext, void (*)(AVFormatContext*)> outGuard(out, [](AVFormatContext* f) {
    if (f->pb) avio_closep(&f->pb);
    avformat_free_context(f);
  });
  AtomicFile file(output);  // published at the end; otherwise its temporary is removed
  const fs::path& temporary = file.temporaryPath();
  out->url = av_strdup(temporary.c_str());

  AVStream* stream = nullptr;
  AVCodecParameters* first = avcodec_parameters_alloc();
  std::unique_ptr<AVCodecParameters, void (*)(AVCodecParameters*)> firstGuard(
      first, [](AVCodecParameters* p) { avcodec_parameters_free(&p); });
  std::int64_t offset = 0;  // in the output stream's time base
  AVPacket* packet = av_packet_alloc();
  std::unique_ptr<AVPacket, void (*)(AVPacket*)> packetGuard(packet, [](AVPacket* p) { av_packet_free(&p); });

  for (std::size_t s = 0; s < segments.size(); ++s) {
    InputFile in(segments[s]);
    const int index = in.videoStream(segments[s]);
    AVStream* source = in.format->streams[index];
    if (s == 0) {
      avcodec_parameters_copy(first, source->codecpar);
      stream = avformat_new_stream(out, nullptr);
      avcodec_parameters_copy(stream->codecpar, source->codecpar);
      stream->codecpar->codec_tag = 0;
      stream->time_base = source->time_base;
      stream->avg_frame_rate = source->avg_frame_rate;
      const int io = avio_open(&out->pb, temporary.c_str(), AVIO_FLAG_WRITE);
      if (io < 0) throw IoError(fmt::format("{}: cannot open for writing: {}", output.string(), averror(io)));
      const int header = avformat_write_header(out, nullptr);
      if (header < 0) throw IoError(fmt::format("{}: cannot write the header: {}", output.string(), averror(header)));
    } else {
      const AVCodecParameters* p = source->codecpar;
      if (p->codec_id != first->codec_id || p->width != first->width || p->height != first->height ||
          p->format != first->format)
        throw InvalidArgument(fmt::format("{}: segment {} ({}) is {} {}x{}; the first segment is {} {}x{}; "
                                          "segments must share codec, size and pixel format",
                                          output.string(), s, segments[s].string(), avcodec_get_name(p->codec_id),
                                          p->width, p->height, avcodec_get_name(first->codec_id), first->width,
                                          first->height));
    }
    std::int64_t end = offset;
    while (av_read_frame(in.format, packet) >= 0) {
      if (packet->stream_index != index) {
        av_packet_unref(packet);
        continue;
      }
      av_packet_rescale_ts(packet, source->time_base, stream->time_base);
      if (packet->pts != AV_NOPTS_VALUE) packet->pts += offset;
      if (packet->dts != AV_NOPTS_VALUE) packet->dts += offset;
      if (packet->pts != AV_NOPTS_VALUE) end = std::max(end, packet->pts + std::max<std::int64_t>(packet->duration, 1));
      packet->stream_index = stream->index;
      packet->pos = -1;
      const int w = av_interleaved_write_frame(out, packet);
      if (w < 0) throw IoError(fmt::format("{}: cannot write segment {}: {}", output.string(), s, averror(w)));
    }
    offset = end;
  }
  if (av_write_trailer(out) < 0) throw IoError(fmt::format("{}: cannot write the trailer", output.string()));
  avio_closep(&out->pb);
  file.commit();
}

std::string libraryVersion() {
  return fmt::format("FFmpeg {} (libavcodec {}.{})", av_version_info(), avcodec_version() >> 16,
                     (avcodec_version() >> 8) & 0xff);
}

std::vector<std::string> availableMovieCodecs() {
  std::vector<std::string> names;
  for (const char* name : {"libvpx-vp9", "libx264", "libx264rgb", "libx265", "libsvtav1", "libaom-av1", "ffv1"})
    if (avcodec_find_encoder_by_name(name)) names.push_back(name);
  return names;
}

}  // namespace kiln::formats::ffmpeg

namespace {

using namespace kiln::formats;
using kiln::formats::ffmpeg::FfmpegEncoder;

const detail::MovieModule kModule{
    [](const std::filesystem::path& path, const MovieOptions& options) -> void* {
      return new FfmpegEncoder(path, options);
    },
    [](void* e, const kiln::RgbaImage& frame) { static_cast<FfmpegEncoder*>(e)->addFrame(frame); },
    [](void* e) { static_cast<FfmpegEncoder*>(e)->finish(); },
    [](void* e) { delete static_cast<FfmpegEncoder*>(e); },
    [](const void* e) { return static_cast<const FfmpegEncoder*>(e)->frames(); },
    [](const void* e) { return static_cast<const FfmpegEncoder*>(e)->width(); },
    [](const void* e) { return static_cast<const FfmpegEncoder*>(e)->height(); },
    [](const void* e) { return static_cast<const FfmpegEncoder*>(e)->codecName(); },
    &kiln::formats::ffmpeg::decodeMovie,
    &kiln::formats::ffmpeg::concatMovies,
    &kiln::formats::ffmpeg::availableMovieCodecs,
    &kiln::formats::ffmpeg::libraryVersion,
};

}  // namespace

extern "C" int kiln_movie_abi() { return kiln::formats::detail::movieModuleInterface(); }
extern "C" const kiln::formats::detail::MovieModule* kiln_movie_module() { return &kModule; }
