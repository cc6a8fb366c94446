#include "bvhtok/video/mp4_writer.hpp"

extern "C" {
#include <libavcodec/avcodec.h>
#include <libavformat/avformat.h>
#include <libavutil/channel_layout.h>
#include <libavutil/log.h>
#include <libavutil/opt.h>
#include <libswscale/swscale.h>
}

#include <algorithm>
#include <cstring>

#include "bvhtok/base/files.hpp"

namespace bvhtok {
inline namespace video {

namespace {

std::string av_error(int code) {
  char text[AV_ERROR_MAX_STRING_SIZE] = {};
  av_strerror(code, text, sizeof text);
  return text;
}

// The growing file in memory, seekable (the MP4 muxer goes back to write sizes).
struct MemoryFile {
  std::string bytes;
  std::size_t position = 0;
};

int write_packet(void* opaque, std::uint8_t* data, int size) {  // FFmpeg 5.1: not const
  MemoryFile& file = *static_cast<MemoryFile*>(opaque);
  if (file.bytes.size() < file.position + static_cast<std::size_t>(size)) file.bytes.resize(file.position + static_cast<std::size_t>(size));
  std::memcpy(&file.bytes[file.position], data, static_cast<std::size_t>(size));
  file.position += static_cast<std::size_t>(size);
  return size;
}

std::int64_t seek(void* opaque, std::int64_t offset, int whence) {
  MemoryFile& file = *static_cast<MemoryFile*>(opaque);
  if (whence & AVSEEK_SIZE) return static_cast<std::int64_t>(file.bytes.size());
  std::int64_t base = 0;
  if ((whence & 3) == SEEK_CUR) base = static_cast<std::int64_t>(file.position);
  if ((whence & 3) == SEEK_END) base = static_cast<std::int64_t>(file.bytes.size());
  if (base + offset < 0) return AVERROR(EINVAL);
  file.position = static_cast<std::size_t>(base + offset);
  return static_cast<std::int64_t>(file.position);
}

struct Encoder {
  AVCodecContext* context = nullptr;
  AVStream* stream = nullptr;
};

}  // namespace

struct Mp4Writer::State {
  Mp4Settings settings;
  MemoryFile file;
  AVFormatContext* format = nullptr;
  AVIOContext* io = nullptr;
  Encoder video, audio;
  SwsContext* scale = nullptr;
  AVFrame* picture = nullptr;
  AVPacket* packet = nullptr;
  std::int64_t frames = 0;

  ~State() {
    sws_freeContext(scale);
    av_frame_free(&picture);
    av_packet_free(&packet);
    avcodec_free_context(&video.context);
    avcodec_free_context(&audio.context);
    if (format) avformat_free_context(format);
    if (io) av_freep(&io->buffer);
    avio_context_free(&io);
  }

  // Sends `frame` (nullptr: flush) and writes every packet the encoder gives back.
  Status encode(Encoder& encoder, AVFrame* frame) {
    int code = avcodec_send_frame(encoder.context, frame);
    if (code < 0) return general_error("the " + std::string(encoder.context->codec->name) + " encoder refused a frame: " + av_error(code));
    for (;;) {
      code = avcodec_receive_packet(encoder.context, packet);
      if (code == AVERROR(EAGAIN) || code == AVERROR_EOF) return {};
      if (code < 0) return general_error("encoding failed: " + av_error(code));
      av_packet_rescale_ts(packet, encoder.context->time_base, encoder.stream->time_base);
      packet->stream_index = encoder.stream->index;
      code = av_interleaved_write_frame(format, packet);
      if (code < 0) return general_error("writing the MP4 failed: " + av_error(code));
    }
  }
};

Mp4Writer::Mp4Writer(std::unique_ptr<State> state) : state_(std::move(state)) {}
Mp4Writer::Mp4Writer(Mp4Writer&&) noexcept = default;
Mp4Writer& Mp4Writer::operator=(Mp4Writer&&) noexcept = default;
Mp4Writer::~Mp4Writer() = default;

Expected<Mp4Writer> Mp4Writer::create(const Mp4Settings& settings) {
  av_log_set_level(AV_LOG_ERROR);  // libx264 and the AAC encoder report statistics on stderr otherwise
  if (settings.width <= 0 || settings.height <= 0 || settings.width % 2 || settings.height % 2)
    return general_error("the video size must be even: " + std::to_string(settings.width) + "x" + std::to_string(settings.height));
  auto s = std::make_unique<State>();
  s->settings = settings;
  if (avformat_alloc_output_context2(&s->format, nullptr, "mp4", nullptr) < 0 || !s->format)
    return general_error("this FFmpeg has no MP4 muxer");
  auto* buffer = static_cast<unsigned char*>(av_malloc(1 << 16));
  s->io = avio_alloc_context(buffer, 1 << 16, 1, &s->file, nullptr, write_packet, seek);
  s->format->pb = s->io;
  s->format->flags |= AVFMT_FLAG_CUSTOM_IO;

  const AVCodec* h264 = avcodec_find_encoder_by_name("libx264");
  if (!h264) h264 = avcodec_find_encoder(AV_CODEC_ID_H264);
  if (!h264) return general_error("this FFmpeg has no H.264 encoder (Debian's libavcodec59 comes with libx264)");
  s->video.context = avcodec_alloc_context3(h264);
  AVCodecContext* v = s->video.context;
  v->width = settings.width;
  v->height = settings.height;
  v->time_base = AVRational{1, settings.fps};
  v->framerate = AVRational{settings.fps, 1};
  v->pix_fmt = AV_PIX_FMT_YUV420P;
  v->gop_size = settings.fps;
  v->max_b_frames = 2;
  v->thread_count = 0;
  if (s->format->oformat->flags & AVFMT_GLOBALHEADER) v->flags |= AV_CODEC_FLAG_GLOBAL_HEADER;
  av_opt_set(v->priv_data, "preset", "veryfast", 0);
  av_opt_set(v->priv_data, "crf", std::to_string(settings.crf).c_str(), 0);
  if (int code = avcodec_open2(v, h264, nullptr); code < 0) return general_error("cannot open the H.264 encoder: " + av_error(code));
  s->video.stream = avformat_new_stream(s->format, nullptr);
  avcodec_parameters_from_context(s->video.stream->codecpar, v);
  s->video.stream->time_base = v->time_base;

  if (settings.audio_rate > 0) {
    const AVCodec* aac = avcodec_find_encoder(AV_CODEC_ID_AAC);
    if (!aac) return general_error("this FFmpeg has no AAC encoder");
    s->audio.context = avcodec_alloc_context3(aac);
    AVCodecContext* a = s->audio.context;
    a->sample_fmt = AV_SAMPLE_FMT_FLTP;
    a->sample_rate = settings.audio_rate;
    av_channel_layout_default(&a->ch_layout, 1);
    a->bit_rate = 96000;
    a->time_base = AVRational{1, settings.audio_rate};
    if (s->format->oformat->flags & AVFMT_GLOBALHEADER) a->flags |= AV_CODEC_FLAG_GLOBAL_HEADER;
    if (int code = avcodec_open2(a, aac, nullptr); code < 0)
      return general_error("cannot open the AAC encoder at " + std::to_string(settings.audio_rate) + " Hz: " + av_error(code));
    s->audio.stream = avformat_new_stream(s->format, nullptr);
    avcodec_parameters_from_context(s->audio.stream->codecpar, a);
    s->audio.stream->time_base = a->time_base;
  }
  if (int code = avformat_write_header(s->format, nullptr); code < 0) return general_error("cannot start the MP4: " + av_error(code));
  s->scale = sws_getContext(settings.width, settings.height, AV_PIX_FMT_RGB24, settings.width, settings.height, AV_PIX_FMT_YUV420P,
                            SWS_BICUBIC, nullptr, nullptr, nullptr);
  s->picture = av_frame_alloc();
  s->picture->format = AV_PIX_FMT_YUV420P;
  s->picture->width = settings.width;
  s->picture->height = settings.height;
  s->packet = av_packet_alloc();
  if (!s->scale || av_frame_get_buffer(s->picture, 0) < 0 || !s->packet) return general_error("out of memory setting up the video encoder");
  return Mp4Writer(std::move(s));
}

Status Mp4Writer::add_frame(const std::uint8_t* rgb) {
  State& s = *state_;
  if (av_frame_make_writable(s.picture) < 0) return general_error("out of memory encoding a frame");
  const std::uint8_t* source[1] = {rgb};
  const int stride[1] = {3 * s.settings.width};
  sws_scale(s.scale, source, stride, 0, s.settings.height, s.picture->data, s.picture->linesize);
  s.picture->pts = s.frames++;
  return s.encode(s.video, s.picture);
}

Status Mp4Writer::add_audio(const std::vector<float>& samples) {
  State& s = *state_;
  if (!s.audio.context) return {};
  AVCodecContext* a = s.audio.context;
  const int chunk = a->frame_size > 0 ? a->frame_size : 1024;
  AVFrame* frame = av_frame_alloc();
  Status status;
  for (std::size_t at = 0; at < samples.size() && status; at += static_cast<std::size_t>(chunk)) {
    const int count = static_cast<int>(std::min<std::size_t>(static_cast<std::size_t>(chunk), samples.size() - at));
    av_frame_unref(frame);
    frame->nb_samples = count;
    frame->format = AV_SAMPLE_FMT_FLTP;
    frame->sample_rate = a->sample_rate;
    av_channel_layout_copy(&frame->ch_layout, &a->ch_layout);
    if (av_frame_get_buffer(frame, 0) < 0) {
      status = general_error("out of memory encoding the audio");
      break;
    }
    std::memcpy(frame->data[0], samples.data() + at, static_cast<std::size_t>(count) * sizeof(float));
    frame->pts = static_cast<std::int64_t>(at);
    status = s.encode(s.audio, frame);
  }
  av_frame_free(&frame);
  return status;
}

Status Mp4Writer::finish(const std::string& path) {
  State& s = *state_;
  if (Status flushed = s.encode(s.video, nullptr); !flushed) return flushed;
  if (s.audio.context)
    if (Status flushed = s.encode(s.audio, nullptr); !flushed) return flushed;
  if (int code = av_write_trailer(s.format); code < 0) return file_error(path, "cannot finish the MP4: " + av_error(code));
  avio_flush(s.io);
  return write_file_atomically(path, s.file.bytes);
}

}  // namespace video
}  // namespace bvhtok
