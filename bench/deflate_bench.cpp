// zlib, libdeflate and ISA-L's igzip on the bytes kiln's PNG writer deflates (issue 20: "zlib ... libdeflate
// is a faster DEFLATE encoder by its authors' figures: measure it"). Reads a PNG (a baked normal
// map, say), filters it as raster/src/image_png.cpp does (Up on every row, 16-bit samples
// big-endian) and deflates the result:
//   zlib banded      level 1, Z_RLE, memLevel 9, bands of ~1 MiB on every core, each ended by a
//                    sync flush so that the bands concatenate into one stream (what kiln does);
//   zlib one thread  the same settings, the whole image as one stream;
//   libdeflate       level 1 and 6, the whole image, one thread (it compresses whole buffers and
//                    ends every buffer with a final block, so it cannot write bands that
//                    concatenate into the one zlib stream a PNG holds);
//   libdeflate bands level 1, independent buffers on every core: the speed a banded libdeflate
//                    would have, were the format to allow it;
//   igzip banded     ISA-L's igzip, levels 0-3, bands ended by a sync flush (what kiln does since
//                    2026-12-24, at level 1), and level 1 in one thread.
// Fastest of five runs each. Usage: deflate_bench IMAGE.png
#include <isa-l/igzip_lib.h>
#include <libdeflate.h>
#include <tbb/parallel_for.h>
#include <zlib.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <functional>
#include <string>
#include <vector>

#include "kiln/raster/image.h"

namespace {

std::vector<uint8_t> filtered_rows(const kiln::Image& im, size_t& row_bytes) {
  const size_t values = size_t(im.width) * im.channels;
  row_bytes = 2 * values + 1;
  std::vector<uint8_t> out(row_bytes * im.height);
  std::vector<uint16_t> above(values, 0), row(values);
  for (int y = 0; y < im.height; ++y) {
    for (size_t i = 0; i < values; ++i)
      row[i] = uint16_t(std::clamp(im.pixels[size_t(y) * values + i], 0.0f, 1.0f) * 65535.0f + 0.5f);
    uint8_t* d = out.data() + size_t(y) * row_bytes;
    d[0] = 2;
    for (size_t i = 0; i < values; ++i) {
      d[1 + 2 * i] = uint8_t((row[i] >> 8) - (above[i] >> 8));
      d[2 + 2 * i] = uint8_t(row[i] - above[i]);
    }
    std::swap(row, above);
  }
  return out;
}

size_t zlib_stream(const uint8_t* in, size_t n, bool last, std::vector<uint8_t>& out) {
  z_stream z{};
  deflateInit2(&z, 1, Z_DEFLATED, -15, 9, Z_RLE);
  out.resize(deflateBound(&z, uLong(n)) + 16);
  z.next_in = const_cast<uint8_t*>(in), z.avail_in = uInt(n);
  z.next_out = out.data(), z.avail_out = uInt(out.size());
  deflate(&z, last ? Z_FINISH : Z_SYNC_FLUSH);
  const size_t size = z.total_out;
  deflateEnd(&z);
  return size;
}

size_t libdeflate_buffer(const uint8_t* in, size_t n, int level, std::vector<uint8_t>& out) {
  libdeflate_compressor* c = libdeflate_alloc_compressor(level);
  out.resize(libdeflate_deflate_compress_bound(c, n));
  const size_t size = libdeflate_deflate_compress(c, in, n, out.data(), out.size());
  libdeflate_free_compressor(c);
  return size;
}

size_t igzip_stream(const uint8_t* in, size_t n, bool last, int level, std::vector<uint8_t>& out) {
  std::vector<uint8_t> level_buffer(ISAL_DEF_LVL3_DEFAULT);
  isal_zstream z;
  isal_deflate_init(&z);
  z.level = uint32_t(level), z.level_buf = level_buffer.data(), z.level_buf_size = uint32_t(level_buffer.size());
  z.end_of_stream = last, z.flush = last ? NO_FLUSH : SYNC_FLUSH;
  out.resize(n + n / 4 + 65536);  // this bench's inputs compress
  z.next_in = const_cast<uint8_t*>(in), z.avail_in = uint32_t(n);
  z.next_out = out.data(), z.avail_out = uint32_t(out.size());
  return isal_deflate(&z) == COMP_OK && z.avail_in == 0 ? z.total_out : 0;
}

// Bands of about 1 MiB of whole rows, compressed in parallel by f(band begin, bytes, last, out).
size_t banded(const std::vector<uint8_t>& data, size_t row_bytes,
              const std::function<size_t(const uint8_t*, size_t, bool, std::vector<uint8_t>&)>& f) {
  const size_t rows = data.size() / row_bytes;
  const size_t per = std::max<size_t>((size_t(1) << 20) / row_bytes, 1), n = (rows + per - 1) / per;
  std::vector<size_t> sizes(n);
  tbb::parallel_for(size_t(0), n, [&](size_t b) {
    std::vector<uint8_t> out;
    const size_t r0 = b * per, r1 = std::min(rows, r0 + per);
    sizes[b] = f(data.data() + r0 * row_bytes, (r1 - r0) * row_bytes, b + 1 == n, out);
  });
  size_t total = 0;
  for (size_t s : sizes) total += s;
  return total;
}

void run(const char* name, const std::function<size_t()>& f, size_t raw) {
  double best = 1e30;
  size_t size = 0;
  for (int i = 0; i < 5; ++i) {
    auto t0 = std::chrono::steady_clock::now();
    size = f();
    best = std::min(best, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  }
  std::printf("| %s | %.4f | %.2f | %.3f |\n", name, best, double(size) / 1e6, double(size) / double(raw));
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: deflate_bench IMAGE.png\n");
    return 2;
  }
  try {
    const kiln::Image im = kiln::read_image(argv[1]);
    size_t row_bytes = 0;
    const std::vector<uint8_t> data = filtered_rows(im, row_bytes);
    std::printf("%s: %dx%d, %d channels, %.2f MB filtered (16-bit)\n\n", argv[1], im.width, im.height, im.channels,
                double(data.size()) / 1e6);
    std::printf("| encoder | seconds | MB | ratio |\n|---|---|---|---|\n");
    std::vector<uint8_t> out;
    run("zlib 1 RLE, banded, all cores (kiln until 2026-12-24)", [&] { return banded(data, row_bytes, zlib_stream); }, data.size());
    run("zlib 1 RLE, one thread", [&] { return zlib_stream(data.data(), data.size(), true, out); }, data.size());
    run("libdeflate 1, one thread", [&] { return libdeflate_buffer(data.data(), data.size(), 1, out); }, data.size());
    run("libdeflate 6, one thread", [&] { return libdeflate_buffer(data.data(), data.size(), 6, out); }, data.size());
    run("libdeflate 1, independent bands, all cores", [&] {
      return banded(data, row_bytes, [](const uint8_t* in, size_t n, bool, std::vector<uint8_t>& o) {
        return libdeflate_buffer(in, n, 1, o);
      });
    }, data.size());
    for (int level = 0; level <= 3; ++level) {
      const std::string name = "igzip " + std::to_string(level) + ", banded, all cores" + (level == 1 ? " (kiln)" : "");
      run(name.c_str(), [&] {
        return banded(data, row_bytes, [level](const uint8_t* in, size_t n, bool last, std::vector<uint8_t>& o) {
          return igzip_stream(in, n, last, level, o);
        });
      }, data.size());
    }
    run("igzip 1, one thread", [&] { return igzip_stream(data.data(), data.size(), true, 1, out); }, data.size());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "deflate_bench: %s\n", e.what());
    return 1;
  }
  return 0;
}
