// PNG reading and writing with libpng (PNG 1.2 spec, ISO/IEC 15948).
//
// libpng reports errors by longjmp. The functions that call it keep only trivially destructible
// locals between setjmp and the last libpng call, so a longjmp skips no destructor; C++ objects
// (pixel buffers, messages) live in the callers.
//
// Writing is tuned for speed. On the golden bunny's 2048² 16-bit normal map, zlib level 1 with
// the Up filter took 0.24 s of CPU against 0.67 s for libpng's defaults (level 6, adaptive
// filters), for 7.5 MB against 7.3 MB. The image data is filtered and deflated here, in bands of
// rows on every core: each band a deflate stream of its own, flushed to a byte boundary and
// concatenated, as pigz does, the Adler-32 checksums combined; each band an IDAT chunk with its
// CRC. libpng writes the chunks around them. The deflate is ISA-L's igzip at its level 1
// (libisal, a Debian package): on that map's 25.2 MB of filtered rows (bench/deflate_bench,
// 2026-12-24) its bands took 0.022 s on both cores for 7.06 MB, where zlib's fastest (level 1,
// run-length matching, memLevel 9) took 0.072 s for 7.64 MB, and the whole bake went from 0.50
// to 0.455 s (medians of ten, interleaved). libdeflate cannot write bands (every buffer ends in
// a final block).
#include "image_png.h"

#include <isa-l/crc.h>
#include <isa-l/igzip_lib.h>
#include <png.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>
#include <zlib.h>

#include <algorithm>
#include <atomic>
#include <cctype>
#include <csetjmp>
#include <cstdio>
#include <cstring>
#include <vector>

#include "kiln/mesh/error.h"
#include "kiln/mesh/memory.h"
#include "pixel_encoding.h"

namespace kiln::detail {

namespace {

struct PngErrors {
  char message[256] = "";
};

void on_error(png_structp png, png_const_charp msg) {
  auto* errors = static_cast<PngErrors*>(png_get_error_ptr(png));
  std::snprintf(errors->message, sizeof errors->message, "%s", msg ? msg : "libpng error");
  png_longjmp(png, 1);
}
void on_warning(png_structp, png_const_charp) {}  // benign (e.g. unknown ancillary chunks)

struct FileCloser {
  FILE* f;
  ~FileCloser() {
    if (f) std::fclose(f);
  }
};

// What one thread reuses from band to band: its deflate buffers and band buffers. Fresh buffers
// per band cost more in page faults and zeroing than the filtering itself (at 2048² 16-bit,
// three image-sized buffers were first-touched per write).
template <class T>
struct BandScratch {
  std::vector<uint8_t> level_buffer = std::vector<uint8_t>(ISAL_DEF_LVL1_DEFAULT);  // igzip level 1's
  std::vector<T> above, row;  // quantized rows
  UninitializedVector<uint8_t> filtered;
};

// Deflates in[0, n) into out[at, ...) as one band of the stream: the last band ends it (a final
// block), the others end on a byte boundary without one (a sync flush). Returns the bytes
// written, 0 on failure. `out` grows if the data does not compress (input plus headers, rarely
// hit); its pages past what is written are never touched.
size_t deflate_band(const uint8_t* in, size_t n, bool last, std::vector<uint8_t>& level_buffer,
                    UninitializedVector<uint8_t>& out, size_t at) {
  if (out.size() < at + n / 2 + 4096) resize_uninitialized(out, at + n / 2 + 4096);
  isal_zstream z;
  isal_deflate_init(&z);
  z.level = 1;
  z.level_buf = level_buffer.data();
  z.level_buf_size = uint32_t(level_buffer.size());
  z.gzip_flag = IGZIP_DEFLATE;
  z.end_of_stream = last;
  z.flush = last ? NO_FLUSH : SYNC_FLUSH;
  z.next_in = const_cast<uint8_t*>(in);
  z.avail_in = uint32_t(n);
  z.next_out = out.data() + at;
  z.avail_out = uint32_t(out.size() - at);
  for (;;) {
    if (isal_deflate(&z) != COMP_OK) return 0;
    // igzip's own test that a flush completed: input consumed and room left in the output.
    const bool done = last ? z.internal_state.state == ZSTATE_END : z.avail_in == 0 && z.avail_out > 0;
    if (done) return z.total_out;
    if (z.avail_out > 0) return 0;  // stopped with room to spare: not a state this code expects
    out.resize(out.size() * 2);
    z.next_out = out.data() + at + z.total_out;
    z.avail_out = uint32_t(out.size() - at - z.total_out);
  }
}

// A PNG chunk around the payload at chunk[8, 8 + payload): its length and type before, its
// CRC-32 (of type and payload) after. ISA-L's crc32_gzip_refl is the CRC PNG and zlib use (the
// reflected IEEE polynomial); libpng would compute it with zlib's, in one thread after the
// bands (3-4 ms of the 2048² normal map's write).
void close_chunk(UninitializedVector<uint8_t>& chunk, size_t payload) {
  png_save_uint_32(chunk.data(), png_uint_32(payload));
  std::memcpy(chunk.data() + 4, "IDAT", 4);
  chunk.resize(8 + payload + 4);
  png_save_uint_32(chunk.data() + 8 + payload, crc32_gzip_refl(0, chunk.data() + 4, 4 + payload));
}

// PNG's Up filter: each byte minus the byte above it, modulo 256, 16-bit samples big-endian
// (the high byte first). SSE2 takes 8 samples a step; GCC left the byte-interleaving loop scalar.
template <class T>
void filter_up(const T* row, const T* above, size_t values, uint8_t* dst) {
  size_t i = 0;
  if constexpr (sizeof(T) == 2) {
#if defined(__SSE2__)
    for (; i + 8 <= values; i += 8) {
      // Bytewise differences of the little-endian samples, then each pair swapped.
      const __m128i d = _mm_sub_epi8(_mm_loadu_si128(reinterpret_cast<const __m128i*>(row + i)),
                                     _mm_loadu_si128(reinterpret_cast<const __m128i*>(above + i)));
      _mm_storeu_si128(reinterpret_cast<__m128i*>(dst + 2 * i), _mm_or_si128(_mm_slli_epi16(d, 8), _mm_srli_epi16(d, 8)));
    }
#endif
    for (; i < values; ++i) {
      dst[2 * i] = uint8_t((row[i] >> 8) - (above[i] >> 8));
      dst[2 * i + 1] = uint8_t(row[i] - above[i]);
    }
  } else {
    for (; i < values; ++i) dst[i] = uint8_t(row[i] - above[i]);
  }
}

// The zlib stream of the image data (quantized, PNG filter Up on every row, 16-bit samples
// big-endian) as whole IDAT chunks: one per band of rows, the zlib header in the first and the
// Adler-32 at the end of the last. Each band quantizes its own rows (and the one above them),
// deflates them straight into its chunk and checksums it.
template <class T>
std::vector<UninitializedVector<uint8_t>> deflate_image(const Image& image, bool srgb) {
  const int height = image.height;
  const size_t values = size_t(image.width) * image.channels, stride = values * sizeof(T);
  const size_t row_bytes = stride + 1;  // the filter byte
  if (height < 1) return {};
  const size_t target_band = size_t(1) << 20;  // raw bytes: bands of about 1 MiB balance well
  const size_t bands = std::clamp<size_t>(row_bytes * height / target_band, 1, size_t(height));
  const size_t rows_per_band = std::max<size_t>((size_t(height) + bands - 1) / bands, 1);
  const size_t n = (size_t(height) + rows_per_band - 1) / rows_per_band;
  std::vector<UninitializedVector<uint8_t>> out(n);
  std::vector<uLong> adler(n), length(n);
  size_t last_payload = 0;  // the last band's chunk is closed after the stream's Adler-32
  std::atomic<bool> failed{false};
  tbb::enumerable_thread_specific<BandScratch<T>> scratch;
  tbb::parallel_for(size_t(0), n, [&](size_t b) {
    BandScratch<T>& s = scratch.local();
    const size_t y0 = b * rows_per_band, y1 = std::min(size_t(height), y0 + rows_per_band);
    s.above.assign(values, T(0));  // the row above the image filters against zeros
    s.row.resize(values);
    if (y0 > 0) quantize(image, srgb, (y0 - 1) * values, y0 * values, s.above.data());
    if (s.filtered.size() < rows_per_band * row_bytes) resize_uninitialized(s.filtered, rows_per_band * row_bytes);
    const size_t band_bytes = (y1 - y0) * row_bytes;
    for (size_t y = y0; y < y1; ++y) {
      quantize(image, srgb, y * values, (y + 1) * values, s.row.data());
      uint8_t* dst = s.filtered.data() + (y - y0) * row_bytes;
      dst[0] = 2;  // Up: each byte minus the byte above it
      filter_up(s.row.data(), s.above.data(), values, dst + 1);
      std::swap(s.row, s.above);
    }
    // Chunk layout: length and type (8 bytes), the zlib header in the first band (2), the
    // deflated band, the Adler-32 of the whole stream after the last (4), the CRC (4).
    const size_t head = b == 0 ? 2 : 0, tail = b + 1 == n ? 4 : 0;
    UninitializedVector<uint8_t>& o = out[b];
    const size_t size = deflate_band(s.filtered.data(), band_bytes, b + 1 == n, s.level_buffer, o, 8 + head);
    if (size == 0) return void(failed = true);
    if (o.size() < 8 + head + size + tail + 4) o.resize(8 + head + size + tail + 4);
    const size_t payload = head + size + tail;
    adler[b] = isal_adler32(1, s.filtered.data(), band_bytes);
    length[b] = uLong(band_bytes);
    if (b == 0) o[8] = 0x78, o[9] = 0x01;  // deflate, 32 KiB window, fastest level; (0x7801 % 31) == 0
    if (b + 1 < n) close_chunk(o, payload);
    else last_payload = payload;
  });
  if (failed) return {};
  uLong sum = adler[0];
  for (size_t b = 1; b < n; ++b) sum = adler32_combine(sum, adler[b], z_off_t(length[b]));
  png_save_uint_32(out.back().data() + 8 + last_payload - 4, png_uint_32(sum));
  close_chunk(out.back(), last_payload);
  return out;
}

// Writes the PNG around the IDAT chunks from deflate_image. Returns false with errors.message set
// on failure.
bool write_rows(FILE* f, const UninitializedVector<uint8_t>* idat, size_t idat_chunks, int width, int height, int channels,
                int depth, bool srgb, const ImageMetadata& metadata, PngErrors& errors) {
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, &errors, on_error, on_warning);
  if (!png) return std::snprintf(errors.message, sizeof errors.message, "out of memory"), false;
  png_infop info = png_create_info_struct(png);
  if (!info || setjmp(png_jmpbuf(png))) {
    png_destroy_write_struct(&png, &info);
    return false;
  }
  static const int kColorType[5] = {0, PNG_COLOR_TYPE_GRAY, PNG_COLOR_TYPE_GRAY_ALPHA, PNG_COLOR_TYPE_RGB,
                                    PNG_COLOR_TYPE_RGB_ALPHA};
  png_init_io(png, f);
  png_set_IHDR(png, info, png_uint_32(width), png_uint_32(height), depth, kColorType[channels], PNG_INTERLACE_NONE,
               PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  if (srgb)
    png_set_sRGB(png, info, PNG_sRGB_INTENT_PERCEPTUAL);
  else
    png_set_gAMA_fixed(png, info, PNG_FP_1);
  std::vector<png_text> texts(1 + metadata.size());
  texts[0].compression = PNG_TEXT_COMPRESSION_NONE;
  texts[0].key = const_cast<png_charp>("oiio:ColorSpace");
  texts[0].text = const_cast<png_charp>(srgb ? "sRGB" : "Linear");
  for (size_t i = 0; i < metadata.size(); ++i) {
    texts[i + 1].compression = PNG_TEXT_COMPRESSION_NONE;
    texts[i + 1].key = const_cast<png_charp>(metadata[i].first.c_str());
    texts[i + 1].text = const_cast<png_charp>(metadata[i].second.c_str());
  }
  png_set_text(png, info, texts.data(), int(texts.size()));
  png_write_info(png, info);
  // The IDAT chunks are whole, CRC included: they go to the file as they are, after what libpng
  // wrote through the same FILE and before its IEND.
  for (size_t c = 0; c < idat_chunks; ++c)
    if (std::fwrite(idat[c].data(), 1, idat[c].size(), f) != idat[c].size()) {
      png_destroy_write_struct(&png, &info);
      return std::snprintf(errors.message, sizeof errors.message, "%s", std::strerror(errno)), false;
    }
  // png_write_end would refuse image data it did not compress itself.
  png_write_chunk(png, reinterpret_cast<png_const_bytep>("IEND"), nullptr, 0);
  png_destroy_write_struct(&png, &info);
  return true;
}

// The header of a PNG, and after it the rows.
struct PngLayout {
  png_uint_32 width = 0, height = 0;
  int channels = 0, depth = 0;
  bool srgb = true;  // PNG's default when the file says nothing
};

// Reads the header into `layout`, then calls back for the row storage and reads the rows.
// Returns false with errors.message set on failure.
template <class Rows>
bool read_file(FILE* f, PngLayout& layout, const Rows& rows_for, PngErrors& errors) {
  png_structp png = png_create_read_struct(PNG_LIBPNG_VER_STRING, &errors, on_error, on_warning);
  if (!png) return std::snprintf(errors.message, sizeof errors.message, "out of memory"), false;
  png_infop info = png_create_info_struct(png);
  if (!info || setjmp(png_jmpbuf(png))) {
    png_destroy_read_struct(&png, &info, nullptr);
    return false;
  }
  png_init_io(png, f);
  png_set_user_limits(png, 1u << 16, 1u << 16);
  png_set_chunk_cache_max(png, 256);
  png_set_keep_unknown_chunks(png, PNG_HANDLE_CHUNK_NEVER, nullptr, 0);
  png_read_info(png, info);
  png_set_expand(png);  // palette -> RGB, grey below 8 bits -> 8, tRNS -> alpha
  png_set_interlace_handling(png);  // Adam7 files are deinterlaced by png_read_image
  if (png_get_bit_depth(png, info) == 16) png_set_swap(png);
  // What the file says of its values, in OpenImageIO's order: gAMA, then sRGB, then its text.
  double gamma = 0;
  if (png_get_gAMA(png, info, &gamma) && gamma > 0) layout.srgb = false;  // linear (1.0) or another gamma
  int intent = 0;
  if (png_get_sRGB(png, info, &intent)) layout.srgb = true;
  png_textp text = nullptr;
  int texts = 0;
  png_get_text(png, info, &text, &texts);
  for (int i = 0; i < texts; ++i)
    if (std::strcmp(text[i].key, "oiio:ColorSpace") == 0 && text[i].text)
      layout.srgb = std::strncmp(text[i].text, "sRGB", 4) == 0 || std::strncmp(text[i].text, "srgb", 4) == 0;
  png_read_update_info(png, info);
  layout.width = png_get_image_width(png, info);
  layout.height = png_get_image_height(png, info);
  layout.channels = png_get_channels(png, info);
  layout.depth = png_get_bit_depth(png, info);
  png_bytepp rows = rows_for(layout);
  if (!rows) {
    png_destroy_read_struct(&png, &info, nullptr);
    return false;
  }
  png_read_image(png, rows);
  png_read_end(png, nullptr);
  png_destroy_read_struct(&png, &info, nullptr);
  return true;
}

}  // namespace

bool has_png_extension(const std::filesystem::path& path) {
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char ch) { return char(std::tolower(ch)); });
  return ext == ".png";
}

bool has_png_signature(const std::filesystem::path& path) {
  FileCloser f{std::fopen(path.c_str(), "rb")};
  png_byte sig[8];
  return f.f && std::fread(sig, 1, 8, f.f) == 8 && png_sig_cmp(sig, 0, 8) == 0;
}

void write_png(const Image& image, const std::filesystem::path& tmp, const std::string& name, PixelType type,
               const ImageMetadata& metadata) {
  if (image.channels > 4) throw Error(name + ": PNG holds at most 4 channels, the image has " + std::to_string(image.channels));
  const bool srgb = image.color_space == ColorSpace::sRGB;
  const int depth = type == PixelType::UInt8 ? 8 : 16;
  const std::vector<UninitializedVector<uint8_t>> idat =
      depth == 8 ? deflate_image<uint8_t>(image, srgb) : deflate_image<uint16_t>(image, srgb);
  if (idat.empty()) throw Error(name + ": cannot write image: zlib failed");
  FileCloser f{std::fopen(tmp.c_str(), "wb")};
  if (!f.f) throw Error(name + ": cannot write image: " + std::strerror(errno));
  PngErrors errors;
  if (!write_rows(f.f, idat.data(), idat.size(), image.width, image.height, image.channels, depth, srgb, metadata, errors))
    throw Error(name + ": cannot write image: " + errors.message);
  if (std::fflush(f.f) != 0 || std::ferror(f.f)) throw Error(name + ": cannot write image: " + std::strerror(errno));
}

namespace {

// Every chunk before IEND must fit in what is left of the file. libpng allocates an ancillary
// chunk whole before reading it: a 116-byte file whose text chunk claimed 1.9 GB made it
// allocate and clear that much (found by fuzzing; Debian's libpng ignores the chunk size limit).
long check_chunk_lengths(FILE* f, const std::string& name) {
  if (std::fseek(f, 0, SEEK_END) != 0) throw Error(name + ": cannot read: " + std::strerror(errno));
  const long size = std::ftell(f);
  long at = 8;  // after the signature
  while (at + 8 <= size) {
    unsigned char header[8];
    if (std::fseek(f, at, SEEK_SET) != 0 || std::fread(header, 1, 8, f) != 8) break;
    const uint32_t length = png_get_uint_32(header);
    if (length > uint32_t(PNG_UINT_31_MAX) || long(length) > size - at - 12) {
      char type[5] = {0};
      for (int k = 0; k < 4; ++k) type[k] = std::isalpha(header[4 + k]) ? char(header[4 + k]) : '?';
      throw Error(name + ": not a readable image: PNG chunk '" + type + "' at byte " + std::to_string(at) + " claims " +
                  std::to_string(length) + " bytes, past the end of the file");
    }
    if (std::memcmp(header + 4, "IEND", 4) == 0) break;
    at += 12 + long(length);
  }
  std::rewind(f);
  return size;
}

}  // namespace

Image read_png(const std::filesystem::path& path) {
  const std::string name = path.string();
  FileCloser f{std::fopen(path.c_str(), "rb")};
  if (!f.f) throw Error(name + ": cannot open: " + std::strerror(errno));
  return read_png(f.f, name);
}

// libpng reads from a FILE*; fmemopen gives one over the bytes, so embedded images take the
// same checked path as files.
Image read_png(const unsigned char* data, size_t size, const std::string& name) {
  FileCloser f{fmemopen(const_cast<unsigned char*>(data), size, "rb")};
  if (!f.f) throw Error(name + ": cannot read: " + std::strerror(errno));
  return read_png(f.f, name);
}

Image read_png(FILE* f, const std::string& name) {
  const long file_size = check_chunk_lengths(f, name);
  std::vector<uint8_t> bytes;
  std::vector<png_bytep> rows;
  PngLayout layout;
  PngErrors errors;
  auto rows_for = [&](const PngLayout& l) -> png_bytepp {
    if (l.channels < 1 || l.channels > 4 || (l.depth != 8 && l.depth != 16)) {
      std::snprintf(errors.message, sizeof errors.message, "unsupported PNG layout (%d channels of %d bits)", l.channels,
                    l.depth);
      return nullptr;
    }
    const size_t stride = size_t(l.width) * l.channels * (l.depth / 8);
    if (stride * l.height > (size_t(1) << 32)) {  // also keeps the float image below 16 GiB
      std::snprintf(errors.message, sizeof errors.message, "%ux%u pixels is more than kiln reads", unsigned(l.width),
                    unsigned(l.height));
      return nullptr;
    }
    // Deflate expands at most 1032:1, so a file cannot hold more pixel bytes than this: a tiny
    // file declaring a huge image is refused before its buffers are allocated.
    if (stride * l.height > size_t(file_size) * 1100 + (size_t(1) << 20)) {
      std::snprintf(errors.message, sizeof errors.message, "%ux%u pixels cannot fit in a %ld-byte file",
                    unsigned(l.width), unsigned(l.height), file_size);
      return nullptr;
    }
    bytes.resize(stride * l.height);
    rows.resize(l.height);
    for (png_uint_32 y = 0; y < l.height; ++y) rows[y] = bytes.data() + y * stride;
    return rows.data();
  };
  if (!read_file(f, layout, rows_for, errors)) throw Error(name + ": not a readable image: " + errors.message);

  Image image(int(layout.width), int(layout.height), layout.channels);
  if (layout.depth == 8) {
    for (size_t i = 0; i < image.pixels.size(); ++i) image.pixels[i] = float(bytes[i] / 255.0);
  } else {
    const auto* words = reinterpret_cast<const uint16_t*>(bytes.data());
    for (size_t i = 0; i < image.pixels.size(); ++i) image.pixels[i] = float(words[i] / 65535.0);
  }
  finish_decoded(image, layout.srgb);
  return image;
}

}  // namespace kiln::detail
