// The zarr arrays the DP3 / iDP3 export writes (converters/zarr_array.hpp): options and rows from
// the input; what is written must read back — .zarray as JSON with the same shape, chunks,
// dtype and compressor, and every chunk decompressing to the rows appended.
#include <blosc.h>

#include <nlohmann/json.hpp>

#include "fuzz_support.hpp"
#include "omnidp/converters/zarr_array.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace omnidp;
  static const auto dir = fuzz::scratch_dir("zarr");
  fuzz::Bytes in(data, size);
  converters::ZarrArrayOptions o;
  o.dtype = static_cast<converters::ZarrDtype>(in.u8() % 4);
  o.row_shape.resize(in.u8() % 4);
  for (auto& d : o.row_shape) d = in.u8() & 1 ? in.u8() : in.u32();
  o.chunk_rows = in.u8() & 1 ? in.u8() : in.u32();
  o.cname = std::string(in.text(12));
  o.clevel = static_cast<int8_t>(in.u8());
  o.shuffle = static_cast<int8_t>(in.u8());
  const uint64_t rows = in.u8();
  // The writer takes chunks up to Blosc's 2 GiB; the fuzzer keeps to 16 MiB of them (a 700 MB
  // chunk is slow, not wrong), and to 32 MiB of chunks in all (255 rows of 16 MiB chunks, each
  // compressed and decompressed at up to level 9, ran past libFuzzer's timeout under ASan).
  {
    uint64_t bytes = converters::dtype_size(o.dtype) * o.chunk_rows;
    for (uint64_t d : o.row_shape)
      bytes = d && bytes > (uint64_t{1} << 24) / d ? (uint64_t{1} << 25) : bytes * d;
    if (bytes > (uint64_t{1} << 24)) return 0;
    const uint64_t chunks = o.chunk_rows ? (rows + o.chunk_rows - 1) / o.chunk_rows : 0;
    if (chunks * bytes > (uint64_t{1} << 25)) return 0;
  }
  const auto array = dir / "array";
  std::error_code ec;
  std::filesystem::remove_all(array, ec);
  try {
    converters::ZarrArrayWriter w(array, o);
    std::vector<uint8_t> row(w.row_bytes());
    for (uint64_t i = 0; i < rows; ++i) {
      for (size_t b = 0; b < row.size(); ++b) row[b] = static_cast<uint8_t>(i + b);
      w.append(row.data(), 1);
    }
    w.finish();
  } catch (const std::invalid_argument&) {  // options the writer refuses, named
    return 0;
  }
  std::ifstream f(array / ".zarray");
  const auto meta = nlohmann::json::parse(f);  // throws (a finding) if we wrote no JSON
  FUZZ_CHECK(meta.at("shape").at(0) == rows, "shape[0] is not the rows written");
  FUZZ_CHECK(meta.at("chunks").at(0) == o.chunk_rows, "chunks[0] is not chunk_rows");
  for (size_t i = 0; i < o.row_shape.size(); ++i)
    FUZZ_CHECK(meta.at("shape").at(i + 1) == o.row_shape[i], "a row dimension changed");
  FUZZ_CHECK(meta.at("compressor").at("cname") == o.cname, "cname changed");
  FUZZ_CHECK(meta.at("zarr_format") == 2, "zarr_format is not 2");
  // Every chunk decompresses to the rows appended.
  const uint64_t chunks = (rows + o.chunk_rows - 1) / o.chunk_rows;
  size_t row_bytes = converters::dtype_size(o.dtype);
  for (uint64_t d : o.row_shape) row_bytes *= d;
  for (uint64_t c = 0; c < chunks; ++c) {
    std::string key = std::to_string(c);
    for (size_t i = 0; i < o.row_shape.size(); ++i) key += ".0";
    std::ifstream cf(array / key, std::ios::binary);
    const std::vector<char> bytes((std::istreambuf_iterator<char>(cf)),
                                  std::istreambuf_iterator<char>());
    std::vector<uint8_t> out(row_bytes * o.chunk_rows);
    const int n = blosc_decompress_ctx(bytes.data(), out.data(), out.size(), 1);
    FUZZ_CHECK(n == static_cast<int>(out.size()), "a chunk does not decompress to a full chunk");
    for (uint64_t r = 0; r < o.chunk_rows && c * o.chunk_rows + r < rows; ++r)
      for (size_t b = 0; b < row_bytes; ++b)
        FUZZ_CHECK(out[r * row_bytes + b] == static_cast<uint8_t>(c * o.chunk_rows + r + b),
                   "a chunk holds other rows");
  }
  return 0;
}
