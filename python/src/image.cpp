// kiln.read_image / kiln.write_image over raster/image.h.
#include <cmath>
#include <cstring>

#include "common.h"
#include "kiln/raster/image.h"

namespace kiln::python {

namespace {

std::string shape_of(const py::array& a) {
  std::string s = "(";
  for (py::ssize_t i = 0; i < a.ndim(); ++i) s += (i ? ", " : "") + std::to_string(a.shape(i));
  return s + (a.ndim() == 1 ? ",)" : ")");
}

// The sRGB decode of raster's pixel encoding (IEC 61966-2-1), for 8/16-bit arrays written as sRGB.
double srgb_decode(double e) { return e <= 0.04045 ? e / 12.92 : std::pow((e + 0.055) / 1.055, 2.4); }

py::array read(const py::object& path) {
  std::filesystem::path p = to_path(path, "path");
  auto img = std::make_unique<Image>(run_released([&] { return read_image(p); }));
  const float* data = img->pixels.data();
  std::vector<py::ssize_t> shape{img->height, img->width, img->channels};
  return owning_array(std::move(img), data, std::move(shape), true);
}

void write(const py::object& path, const py::handle& array, bool srgb, const py::object& type) {
  std::filesystem::path p = to_path(path, "path");
  py::array a = py::module_::import("numpy").attr("asarray")(array);
  if (a.ndim() != 2 && a.ndim() != 3)
    throw py::value_error("image must be H×W or H×W×C, got shape " + shape_of(a));
  const py::ssize_t h = a.shape(0), w = a.shape(1), c = a.ndim() == 3 ? a.shape(2) : 1;
  if (h < 1 || w < 1 || c < 1 || h > (1 << 20) || w > (1 << 20) || c > 64)
    throw py::value_error("image must be H×W or H×W×C with H, W ≥ 1 and 1 ≤ C ≤ 64, got shape " + shape_of(a));
  const std::string dtype = py::str(a.dtype());
  ImageWriteOptions options;
  Image img;
  img.width = int(w);
  img.height = int(h);
  img.channels = int(c);
  img.color_space = srgb ? ColorSpace::sRGB : ColorSpace::Linear;
  const size_t n = size_t(w) * h * c;
  auto integers = [&](auto tag, double max) {
    using T = decltype(tag);
    auto arr = py::array_t<T, py::array::c_style | py::array::forcecast>::ensure(a);
    const T* d = arr.data();
    img.pixels.resize(n);
    const bool alpha_last = c == 2 || c == 4;
    for (size_t i = 0; i < n; ++i) {
      double v = d[i] / max;
      // Integer arrays are file values: sRGB-encoded when srgb (alpha never), so memory gets the
      // linear value the writer encodes back to the same integer.
      if (srgb && !(alpha_last && int(i % c) == c - 1)) v = srgb_decode(v);
      img.pixels[i] = float(v);
    }
  };
  if (dtype == "uint8") {
    integers(uint8_t{}, 255.0);
    options.type = PixelType::UInt8;
  } else if (dtype == "uint16") {
    integers(uint16_t{}, 65535.0);
    options.type = PixelType::UInt16;
  } else if (dtype == "float32" || dtype == "float64" || dtype == "float16") {
    auto arr = py::array_t<float, py::array::c_style | py::array::forcecast>::ensure(a);
    img.pixels.assign(arr.data(), arr.data() + n);
    options.type = PixelType::Float;
  } else {
    throw py::value_error("image must be float32, float64, uint8 or uint16, got dtype " + dtype);
  }
  if (!type.is_none()) {
    std::string t = type.cast<std::string>();
    check_choice(t, "type", {"uint8", "uint16", "half", "float"});
    options.type = t == "uint8" ? PixelType::UInt8 : t == "uint16" ? PixelType::UInt16 : t == "half" ? PixelType::Half : PixelType::Float;
  }
  run_released([&] { write_image(img, p, options); });
}

}  // namespace

void bind_image(py::module_& m) {
  m.def("read_image", &read, py::arg("path"),
        "Reads an image (PNG, EXR, TIFF, anything OpenImageIO reads) as a float32 H×W×C array, row 0 at the "
        "top, linear values (sRGB files decoded). Raises kiln.Error naming the file.");
  m.def("write_image", &write, py::arg("path"), py::arg("array"), py::arg("srgb") = false,
        py::arg("type") = py::none(),
        "Writes an H×W or H×W×C array (float32/float64: linear values, stored as float, PNG as 16-bit; "
        "uint8/uint16: the file's integer values) by extension (.png, .exr, .tif), atomically. srgb: the "
        "file is sRGB-encoded (colour channels; float arrays are linear and encoded on write, integer "
        "arrays are taken as already encoded). type: 'uint8', 'uint16', 'half' or 'float' overrides the "
        "file's pixel type.");
}

}  // namespace kiln::python
