#include <pcl_mchmm/common/file_checks.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <vector>

namespace pcl_mchmm {

namespace {

bool
fail (std::string* error, const std::string& name, const std::string& message)
{
  if (error != nullptr)
    *error = name + ": " + message;
  return false;
}

std::vector<std::string>
splitWords (const std::string& line)
{
  std::istringstream in (line);
  std::vector<std::string> words;
  std::string w;
  while (in >> w)
    words.push_back (w);
  return words;
}

/// A decimal count: digits only (no sign, no exponent), at most `max`.
bool
parseCount (const std::string& s, std::uint64_t max, std::uint64_t& value)
{
  if (s.empty() || s.size() > 19 ||
      !std::all_of (
          s.begin(), s.end(), [] (unsigned char c) { return std::isdigit (c); }))
    return false;
  value = std::strtoull (s.c_str(), nullptr, 10);
  return value <= max;
}

bool
parseFiniteDouble (const std::string& s, double& value)
{
  errno = 0;
  char* end = nullptr;
  value = std::strtod (s.c_str(), &end);
  return end != s.c_str() && *end == '\0' && errno != ERANGE && std::isfinite (value);
}

/// Next header line (without "\r\n" or "\n") starting at `pos`; false when the header
/// runs out before a newline.
bool
nextLine (const std::string& bytes, std::size_t& pos, std::string& line)
{
  const std::size_t end = bytes.find ('\n', pos);
  if (end == std::string::npos)
    return false;
  line = bytes.substr (pos, end - pos);
  if (!line.empty() && line.back() == '\r')
    line.pop_back();
  pos = end + 1;
  return true;
}

// --- PLY
// ------------------------------------------------------------------------------

/// A scalar PLY type: its size in bytes and whether it holds integers (and is signed).
struct PlyType {
  int size = 0;
  bool integral = false;
  bool is_signed = false;
};

bool
plyType (const std::string& name, PlyType& type)
{
  static const std::map<std::string, PlyType> kTypes = {{"char", {1, true, true}},
                                                        {"int8", {1, true, true}},
                                                        {"uchar", {1, true, false}},
                                                        {"uint8", {1, true, false}},
                                                        {"short", {2, true, true}},
                                                        {"int16", {2, true, true}},
                                                        {"ushort", {2, true, false}},
                                                        {"uint16", {2, true, false}},
                                                        {"int", {4, true, true}},
                                                        {"int32", {4, true, true}},
                                                        {"uint", {4, true, false}},
                                                        {"uint32", {4, true, false}},
                                                        {"float", {4, false, true}},
                                                        {"float32", {4, false, true}},
                                                        {"double", {8, false, true}},
                                                        {"float64", {8, false, true}}};
  const auto it = kTypes.find (name);
  if (it == kTypes.end())
    return false;
  type = it->second;
  return true;
}

struct PlyProperty {
  std::string name;
  bool is_list = false;
  PlyType count_type, value_type;
};

struct PlyElement {
  std::string name;
  std::uint64_t count = 0;
  std::vector<PlyProperty> properties;
};

/// Reads the element instances one value at a time, from ascii tokens or binary bytes.
class PlyBodyReader {
public:
  PlyBodyReader (const std::string& bytes, std::size_t pos, bool ascii, bool big_endian)
  : bytes_ (bytes), pos_ (pos), ascii_ (ascii), big_endian_ (big_endian)
  {}

  /// Reads one value of `type`; integers come back exactly, floats are only checked
  /// to parse. False when the body ends early or an ascii token is not a number of
  /// that type.
  bool
  read (const PlyType& type, double& value)
  {
    return ascii_ ? readToken (type, value) : readBinary (type, value);
  }

  /// Whether `n` more values of `type` can still be in the body (a cheap bound that
  /// stops a list count from claiming more than the file holds).
  bool
  canHold (std::uint64_t n, const PlyType& type) const
  {
    const std::uint64_t left = bytes_.size() - std::min (pos_, bytes_.size());
    // ascii: each value takes a character and a separator (the last may have none).
    return ascii_ ? n <= (left + 1) / 2 : n <= left / type.size;
  }

private:
  bool
  readToken (const PlyType& type, double& value)
  {
    while (pos_ < bytes_.size() &&
           std::isspace (static_cast<unsigned char> (bytes_[pos_])))
      ++pos_;
    const std::size_t start = pos_;
    while (pos_ < bytes_.size() &&
           !std::isspace (static_cast<unsigned char> (bytes_[pos_])))
      ++pos_;
    if (start == pos_)
      return false;
    const std::string token = bytes_.substr (start, pos_ - start);
    char* end = nullptr;
    if (type.integral) {
      errno = 0;
      const long long v = std::strtoll (token.c_str(), &end, 10);
      if (*end != '\0' || errno == ERANGE)
        return false;
      const long long bits = 8LL * type.size;
      const long long lo = type.is_signed ? -(1LL << (bits - 1)) : 0;
      const long long hi = type.is_signed ? (1LL << (bits - 1)) - 1 : (1LL << bits) - 1;
      if (v < lo || v > hi)
        return false;
      value = static_cast<double> (v);
      return true;
    }
    value = std::strtod (token.c_str(), &end);
    return end != token.c_str() && *end == '\0';
  }

  bool
  readBinary (const PlyType& type, double& value)
  {
    if (bytes_.size() - pos_ < static_cast<std::size_t> (type.size))
      return false;
    unsigned char raw[8];
    std::memcpy (raw, bytes_.data() + pos_, type.size);
    pos_ += type.size;
    if (big_endian_)
      std::reverse (raw, raw + type.size);
    // Little endian from here on; only integers need their value (counts, indices).
    if (!type.integral) {
      value = 0.0;
      return true;
    }
    std::uint64_t u = 0;
    for (int i = type.size - 1; i >= 0; --i)
      u = (u << 8) | raw[i];
    if (type.is_signed && (raw[type.size - 1] & 0x80))
      value = static_cast<double> (static_cast<std::int64_t> (u) -
                                   (static_cast<std::int64_t> (1) << (8 * type.size)));
    else
      value = static_cast<double> (u);
    return true;
  }

  const std::string& bytes_;
  std::size_t pos_;
  bool ascii_, big_endian_;
};

} // namespace

bool
readWholeFile (const std::string& path, std::string& bytes, std::string* error)
{
  bytes.clear();
  std::ifstream in (path, std::ios::binary);
  if (!in)
    return fail (error, path, "cannot open the file");
  std::ostringstream buffer;
  buffer << in.rdbuf();
  if (in.bad())
    return fail (error, path, "cannot read the file");
  bytes = buffer.str();
  return true;
}

bool
checkPLYData (const std::string& bytes, std::string* error, const std::string& name)
{
  std::size_t pos = 0;
  std::string line;
  if (!nextLine (bytes, pos, line) || line != "ply")
    return fail (error, name, "not a PLY file (the first line must be 'ply')");
  bool ascii = false, big_endian = false, have_format = false;
  std::vector<PlyElement> elements;
  std::uint64_t num_cols = 0, num_rows = 0;
  while (true) {
    if (!nextLine (bytes, pos, line))
      return fail (error, name, "the header has no end_header line");
    // PCL's callbacks see the raw line and assert it starts with its keyword (fuzz_ply:
    // ply_io.cpp:498 on "\fobj_info ..."): a header line starts with a letter and holds
    // no control character but tabs.
    if (!line.empty() && (!std::isalpha (static_cast<unsigned char> (line[0])) ||
                          std::any_of (line.begin(), line.end(), [] (unsigned char c) {
                            return c < 0x20 && c != '\t';
                          })))
      return fail (
          error, name, "malformed header line (leading blank or control byte)");
    const std::vector<std::string> w = splitWords (line);
    if (w.empty())
      continue;
    if (w[0] == "end_header")
      break;
    if (w[0] == "comment")
      continue;
    if (w[0] == "obj_info") {
      // PCL reads the grid size of a range scan from these two.
      if (w.size() >= 2 && (w[1] == "num_cols" || w[1] == "num_rows")) {
        // Once, and before the elements: PCL sizes the cloud as it meets them
        // (fuzz_ply: a num_cols after the vertex element reached ply_io.cpp:298 again).
        std::uint64_t v = 0;
        std::uint64_t& size = w[1] == "num_cols" ? num_cols : num_rows;
        if (w.size() != 3 || !parseCount (w[2], kMaxFileElements, v) || v == 0 ||
            size != 0 || !elements.empty())
          return fail (error, name, "bad or misplaced '" + line + "'");
        size = v;
      }
      continue;
    }
    if (w[0] == "format") {
      if (have_format || w.size() != 3 || w[2] != "1.0" ||
          (w[1] != "ascii" && w[1] != "binary_little_endian" &&
           w[1] != "binary_big_endian"))
        return fail (error, name, "bad format line '" + line + "'");
      have_format = true;
      ascii = w[1] == "ascii";
      big_endian = w[1] == "binary_big_endian";
      continue;
    }
    if (w[0] == "element") {
      PlyElement e;
      if (w.size() != 3 || !parseCount (w[2], kMaxFileElements, e.count))
        return fail (error,
                     name,
                     "bad element line '" + line + "' (the count must be 0.." +
                         std::to_string (kMaxFileElements) + ")");
      e.name = w[1];
      for (const auto& other : elements)
        if (other.name == e.name)
          return fail (error, name, "element '" + e.name + "' is declared twice");
      elements.push_back (e);
      continue;
    }
    if (w[0] == "property") {
      if (elements.empty())
        return fail (error, name, "a property comes before any element");
      PlyProperty p;
      bool ok = false;
      if (w.size() == 5 && w[1] == "list") {
        p.is_list = true;
        p.name = w[4];
        ok = plyType (w[2], p.count_type) && p.count_type.integral &&
             plyType (w[3], p.value_type);
      }
      else if (w.size() == 3) {
        p.name = w[2];
        ok = plyType (w[1], p.value_type);
      }
      if (!ok)
        return fail (error, name, "bad property line '" + line + "'");
      for (const auto& other : elements.back().properties)
        if (other.name == p.name)
          return fail (error, name, "property '" + p.name + "' is declared twice");
      elements.back().properties.push_back (p);
      continue;
    }
    return fail (error, name, "unknown header line '" + line + "'");
  }
  if (!have_format)
    return fail (error, name, "the header has no format line");

  const PlyElement* vertex = nullptr;
  for (const auto& e : elements)
    if (e.name == "vertex")
      vertex = &e;
  if (vertex == nullptr || vertex->count == 0)
    return fail (error, name, "no vertex element (or zero vertices)");
  for (const char* axis : {"x", "y", "z"}) {
    const auto it =
        std::find_if (vertex->properties.begin(),
                      vertex->properties.end(),
                      [&] (const PlyProperty& p) { return p.name == axis; });
    if (it == vertex->properties.end() || it->is_list)
      return fail (
          error, name, std::string ("the vertex element has no scalar ") + axis);
  }
  // PCL sizes an organized cloud from num_cols x num_rows: a range grid must have one
  // cell per pixel and no more vertices than cells; without a range grid the vertices
  // are the pixels themselves (fuzz_ply found the assertion at ply_io.cpp:298 through a
  // grid size with no range_grid element).
  const PlyElement* grid = nullptr;
  for (const auto& e : elements)
    if (e.name == "range_grid")
      grid = &e;
  const std::uint64_t cells = num_cols * num_rows;
  if ((grid != nullptr || num_cols != 0 || num_rows != 0) &&
      (num_cols == 0 || num_rows == 0 ||
       (grid != nullptr ? grid->count != cells || vertex->count > cells
                        : vertex->count != cells)))
    return fail (error,
                 name,
                 "num_cols x num_rows = " + std::to_string (num_cols) + " x " +
                     std::to_string (num_rows) + " does not fit the " +
                     std::to_string (vertex->count) + " vertices" +
                     (grid != nullptr
                          ? " and the " + std::to_string (grid->count) + " grid cells"
                          : std::string()));

  PlyBodyReader body (bytes, pos, ascii, big_endian);
  for (const auto& e : elements) {
    // Face and range-grid lists index the vertices; so do PCL's copies of them.
    const bool indexes_vertices = e.name == "face" || e.name == "range_grid";
    for (std::uint64_t i = 0; i < e.count; ++i)
      for (const auto& p : e.properties) {
        double value = 0.0;
        if (!p.is_list) {
          if (!body.read (p.value_type, value))
            return fail (error,
                         name,
                         "element " + e.name + " " + std::to_string (i) +
                             ": missing or bad value for " + p.name);
          continue;
        }
        if (!body.read (p.count_type, value) || value < 0 ||
            !body.canHold (static_cast<std::uint64_t> (value), p.value_type))
          return fail (error,
                       name,
                       "element " + e.name + " " + std::to_string (i) +
                           ": bad or oversized list count for " + p.name);
        const auto n = static_cast<std::uint64_t> (value);
        if (e.name == "range_grid" && n > 1)
          return fail (error,
                       name,
                       "range grid cell " + std::to_string (i) + " lists " +
                           std::to_string (n) + " vertices (at most 1)");
        for (std::uint64_t k = 0; k < n; ++k) {
          if (!body.read (p.value_type, value))
            return fail (error,
                         name,
                         "element " + e.name + " " + std::to_string (i) +
                             ": truncated list " + p.name);
          if (indexes_vertices && (!p.value_type.integral || value < 0 ||
                                   value >= static_cast<double> (vertex->count)))
            return fail (error,
                         name,
                         e.name + " " + std::to_string (i) + " references vertex " +
                             std::to_string (value) + " (the file has " +
                             std::to_string (vertex->count) + " vertices)");
        }
      }
  }
  return true;
}

bool
checkPLYFile (const std::string& path, std::string* error)
{
  std::string bytes;
  return readWholeFile (path, bytes, error) && checkPLYData (bytes, error, path);
}

bool
checkPCDData (const std::string& bytes, std::string* error, const std::string& name)
{
  std::size_t pos = 0;
  std::string line;
  std::vector<std::string> fields;
  std::vector<std::uint64_t> sizes, counts;
  std::vector<std::string> types;
  std::uint64_t width = 0, height = 1, points = 0;
  std::set<std::string> seen;
  std::string data;
  while (data.empty()) {
    const std::size_t line_start = pos;
    if (!nextLine (bytes, pos, line))
      return fail (error, name, "the header has no DATA line (or it does not end)");
    const std::vector<std::string> w = splitWords (line);
    // PCL's header reader skips only lines that are empty to the byte; one holding
    // nothing but white space (a lone '\r') ends its header there, and it then reads
    // the body with no fields (a fuzzer's SEGV).
    if (w.empty() && pos - line_start > 1)
      return fail (error,
                   name,
                   "a header line holds only white space (PCL would end the header "
                   "there)");
    if (w.empty() || w[0][0] == '#')
      continue;
    // Header words are printable ASCII: a field name holding NUL or high bytes reached
    // PCL's conversion as a heap overflow in the fuzzer.
    for (const char c : line)
      if ((c < 0x20 || c > 0x7e) && c != '\t' && c != '\r')
        return fail (error,
                     name,
                     "a header line holds a control or non-ASCII byte (" +
                         std::to_string (static_cast<unsigned char> (c)) + ")");
    std::string key = w[0] == "COLUMNS" ? "FIELDS" : w[0];
    if (!seen.insert (key).second)
      return fail (error, name, key + " appears twice");
    const std::vector<std::string> values (w.begin() + 1, w.end());
    const bool per_field = key == "SIZE" || key == "TYPE" || key == "COUNT";
    if (per_field && (fields.empty() || values.size() != fields.size()))
      return fail (
          error, name, key + " must follow FIELDS and give one value per field");
    if (key == "VERSION")
      continue;
    if (key == "FIELDS") {
      if (values.empty() || values.size() > 10000)
        return fail (error, name, "FIELDS must name 1..10000 fields");
      fields = values;
    }
    else if (key == "SIZE" || key == "COUNT") {
      auto& out = key == "SIZE" ? sizes : counts;
      for (const auto& v : values) {
        std::uint64_t n = 0;
        if (!parseCount (v, key == "SIZE" ? 8 : 1u << 20, n) || n == 0)
          return fail (error, name, "bad " + key + " value '" + v + "'");
        out.push_back (n);
      }
    }
    else if (key == "TYPE")
      types = values;
    else if (key == "WIDTH" || key == "HEIGHT" || key == "POINTS") {
      std::uint64_t n = 0;
      if (values.size() != 1 || !parseCount (values[0], kMaxFileElements, n))
        return fail (error,
                     name,
                     "bad " + key + " (a count up to " +
                         std::to_string (kMaxFileElements) + ")");
      (key == "WIDTH" ? width : key == "HEIGHT" ? height : points) = n;
    }
    else if (key == "VIEWPOINT") {
      double v;
      if (values.size() != 7 ||
          !std::all_of (values.begin(), values.end(), [&] (const std::string& s) {
            return parseFiniteDouble (s, v);
          }))
        return fail (error, name, "VIEWPOINT must be 7 finite numbers");
    }
    else if (key == "DATA") {
      if (values.size() != 1 || (values[0] != "ascii" && values[0] != "binary" &&
                                 values[0] != "binary_compressed"))
        return fail (error, name, "DATA must be ascii, binary or binary_compressed");
      data = values[0];
    }
    else
      return fail (error, name, "unknown header keyword '" + w[0] + "'");
  }
  // PCL's header reader does not stop at DATA: it reads on, skipping empty and comment
  // lines, and takes every following line whose first word begins with a keyword as
  // header too, until another line. A FIELDS or SIZE line there re-defines the points
  // PCL then reads (the fuzzer's heap overflow in pcl::fromPCLPointCloud2).
  for (std::size_t p = pos; p < bytes.size();) {
    std::size_t end = bytes.find ('\n', p);
    if (end == std::string::npos)
      end = bytes.size();
    const std::string raw = bytes.substr (p, end - p);
    p = end + 1;
    if (raw.empty())
      continue;
    const std::vector<std::string> w = splitWords (raw);
    if (w.empty() || w[0][0] != '#') {
      static const char* const kKeywords[] = {"VERSION",
                                              "FIELDS",
                                              "COLUMNS",
                                              "SIZE",
                                              "TYPE",
                                              "COUNT",
                                              "WIDTH",
                                              "HEIGHT",
                                              "VIEWPOINT",
                                              "POINTS",
                                              "DATA"};
      for (const char* k : kKeywords)
        if (!w.empty() && w[0].compare (0, std::strlen (k), k) == 0)
          return fail (error,
                       name,
                       "a header keyword (" + std::string (k) +
                           ") follows DATA, which PCL would read as header");
      break;
    }
  }
  if (fields.empty() || sizes.size() != fields.size() ||
      types.size() != fields.size() || !seen.count ("WIDTH") || !seen.count ("POINTS"))
    return fail (error, name, "the header needs FIELDS, SIZE, TYPE, WIDTH and POINTS");
  if (counts.empty())
    counts.assign (fields.size(), 1);
  std::uint64_t point_bytes = 0, values_per_point = 0;
  for (std::size_t i = 0; i < fields.size(); ++i) {
    const std::uint64_t s = sizes[i];
    const bool ok = types[i] == "F" ? (s == 4 || s == 8)
                                    : (types[i] == "I" || types[i] == "U") &&
                                          (s == 1 || s == 2 || s == 4);
    if (!ok)
      return fail (error,
                   name,
                   "field " + fields[i] + " has TYPE " + types[i] + " with SIZE " +
                       std::to_string (s));
    point_bytes += s * counts[i];
    values_per_point += counts[i];
  }
  if (height == 0 || width * height != points)
    return fail (error,
                 name,
                 "WIDTH x HEIGHT (" + std::to_string (width) + " x " +
                     std::to_string (height) + ") is not POINTS (" +
                     std::to_string (points) + ")");
  const std::uint64_t total = points * point_bytes;
  if (total > kMaxFileBytes)
    return fail (error, name, "the header announces more than 2 GiB of points");
  const std::uint64_t left = bytes.size() - pos;
  bool fits = true;
  if (data == "binary")
    fits = left >= total;
  else if (data == "ascii") {
    fits = points == 0 || left + 1 >= 2 * points * values_per_point;
    // A line with fewer values than a point: PCL warns ("possibly malformed") and
    // reads on, so the cloud would hold made-up or shifted points; refuse it as
    // corrupt. PCL's rules: lines end at '\n', are trimmed of white space, empty ones
    // are skipped, tokens are split at '\t', '\r' and ' ', and lines after the
    // announced points are ignored.
    std::uint64_t line_number = 0, point = 0;
    for (std::size_t begin = pos; fits && point < points && begin < bytes.size();) {
      std::size_t end = bytes.find ('\n', begin);
      if (end == std::string::npos)
        end = bytes.size();
      ++line_number;
      const auto space = [] (char c) {
        return std::isspace (static_cast<unsigned char> (c)) != 0;
      };
      std::size_t first = begin, last = end;
      while (first < last && space (bytes[first]))
        ++first;
      while (last > first && space (bytes[last - 1]))
        --last;
      std::uint64_t tokens = 0;
      bool in_token = false;
      for (std::size_t i = first; i < last; ++i) {
        const char c = bytes[i];
        const bool separator = c == ' ' || c == '\t' || c == '\r';
        if (!separator && !in_token)
          ++tokens;
        in_token = !separator;
      }
      begin = end + 1;
      if (tokens == 0)
        continue;
      if (tokens < values_per_point)
        return fail (error,
                     name,
                     "ascii data line " + std::to_string (line_number) + " holds " +
                         std::to_string (tokens) + " values, a point needs " +
                         std::to_string (values_per_point));
      ++point;
    }
  }
  else {
    // binary_compressed: two little-endian uint32 sizes, then the LZF block.
    fits = left >= 8;
    if (fits) {
      std::uint32_t compressed = 0, uncompressed = 0;
      for (int i = 3; i >= 0; --i) {
        compressed = (compressed << 8) | static_cast<unsigned char> (bytes[pos + i]);
        uncompressed =
            (uncompressed << 8) | static_cast<unsigned char> (bytes[pos + 4 + i]);
      }
      fits = uncompressed == total && compressed <= left - 8 &&
             (total == 0 || compressed > 0);
    }
  }
  if (!fits)
    return fail (error,
                 name,
                 "the " + data + " data cannot hold the " + std::to_string (points) +
                     " points the header announces (truncated or corrupt)");
  return true;
}

bool
checkPCDFile (const std::string& path, std::string* error)
{
  std::string bytes;
  return readWholeFile (path, bytes, error) && checkPCDData (bytes, error, path);
}

} // namespace pcl_mchmm
