#include <pcl_mchmm/common/atomic_write.h>
#include <pcl_mchmm/common/file_checks.h>
#include <pcl_mchmm/mesh/off_io.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cfloat>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iomanip>
#include <iterator>
#include <sstream>

namespace pcl_mchmm {
namespace mesh {

namespace {

/// Splits the text into whitespace tokens, remembering each token's line; `#` starts a
/// comment.
class Tokenizer {
public:
  Tokenizer (const std::string& text, const std::string& name)
  : text_ (text), name_ (name)
  {}

  /// Next token on the current logical position; false at end of input.
  bool
  next (std::string& token)
  {
    skipSpaceAndComments();
    if (pos_ >= text_.size())
      return false;
    const std::size_t start = pos_;
    while (pos_ < text_.size() &&
           !std::isspace (static_cast<unsigned char> (text_[pos_])) &&
           text_[pos_] != '#')
      ++pos_;
    token = text_.substr (start, pos_ - start);
    token_line_ = line_;
    return true;
  }

  /// Tokens remaining on the line of the last token returned.
  std::vector<std::string>
  restOfLine ()
  {
    std::vector<std::string> out;
    while (true) {
      while (pos_ < text_.size() && text_[pos_] != '\n' &&
             std::isspace (static_cast<unsigned char> (text_[pos_])))
        ++pos_;
      if (pos_ >= text_.size() || text_[pos_] == '\n' || text_[pos_] == '#')
        break;
      const std::size_t start = pos_;
      while (pos_ < text_.size() &&
             !std::isspace (static_cast<unsigned char> (text_[pos_])) &&
             text_[pos_] != '#')
        ++pos_;
      out.push_back (text_.substr (start, pos_ - start));
    }
    return out;
  }

  /// Bytes not yet tokenized: the most a header count can ask of the rest of the file.
  std::size_t
  bytesLeft () const
  {
    return text_.size() - pos_;
  }

  std::string
  where () const
  {
    return name_ + ":" + std::to_string (token_line_) + ": ";
  }
  std::string
  whereEnd () const
  {
    return name_ + ":" + std::to_string (line_) + ": ";
  }

private:
  void
  skipSpaceAndComments ()
  {
    while (pos_ < text_.size()) {
      const char c = text_[pos_];
      if (c == '\n') {
        ++line_;
        ++pos_;
      }
      else if (std::isspace (static_cast<unsigned char> (c)))
        ++pos_;
      else if (c == '#') {
        while (pos_ < text_.size() && text_[pos_] != '\n')
          ++pos_;
      }
      else
        break;
    }
  }

  const std::string& text_;
  std::string name_;
  std::size_t pos_ = 0;
  int line_ = 1;
  int token_line_ = 1;
};

constexpr double kMaxCoordinate = FLT_MAX;

bool
toDouble (const std::string& s, double& value)
{
  errno = 0;
  char* end = nullptr;
  value = std::strtod (s.c_str(), &end);
  return end != s.c_str() && *end == '\0' && errno != ERANGE;
}

bool
toLong (const std::string& s, long& value)
{
  errno = 0;
  char* end = nullptr;
  value = std::strtol (s.c_str(), &end, 10);
  return end != s.c_str() && *end == '\0' && errno != ERANGE;
}

bool
fail (std::string* error, const std::string& message)
{
  if (error != nullptr)
    *error = message;
  return false;
}

bool
parseInto (const std::string& text,
           PolygonSoup& soup,
           std::string* error,
           const std::string& source_name)
{
  Tokenizer tok (text, source_name);
  std::string token;
  if (!tok.next (token))
    return fail (error, source_name + ": empty file (expected the OFF keyword)");
  // Variants whose per-vertex extras (colours, normals, texture coordinates) follow x y
  // z on the vertex line are read by ignoring the extras (CGAL's dino.off is COFF);
  // 4OFF / nOFF change the dimension.
  static const char* const kAccepted[] = {
      "OFF", "COFF", "NOFF", "CNOFF", "STOFF", "STCOFF", "STNOFF", "STCNOFF"};
  if (std::find (std::begin (kAccepted), std::end (kAccepted), token) ==
      std::end (kAccepted)) {
    if (token.size() > 3 && token.compare (token.size() - 3, 3, "OFF") == 0)
      return fail (
          error,
          tok.where() + "the " + token +
              " variant (not 3-D vertices) is not supported; convert to plain OFF");
    return fail (error,
                 tok.where() + "expected the OFF keyword, found '" + token + "'");
  }
  long counts[3];
  for (int i = 0; i < 3; ++i) {
    if (!tok.next (token))
      return fail (error, tok.whereEnd() + "truncated header (expected 'nv nf ne')");
    if (i == 0 && token == "BINARY")
      return fail (error, tok.where() + "binary OFF is not supported");
    if (!toLong (token, counts[i]) || counts[i] < 0)
      return fail (error,
                   tok.where() + "bad count '" + token + "' in the 'nv nf ne' header");
  }
  const long nv = counts[0], nf = counts[1];
  if (nv == 0)
    return fail (error, tok.where() + "the header declares no vertices");
  if (static_cast<std::uint64_t> (nv) > kMaxFileElements ||
      static_cast<std::uint64_t> (nf) > kMaxFileElements)
    return fail (error,
                 tok.where() + "the header declares " + std::to_string (nv) +
                     " vertices and " + std::to_string (nf) + " faces (at most " +
                     std::to_string (kMaxFileElements) + " each)");
  // Counts never size an allocation beyond what the rest of the file can hold (a
  // vertex takes at least 6 bytes, a face 8, a corner 2): a 25-byte file claiming a
  // billion vertices ends as "truncated", not as a 24 GB allocation.
  soup.vertices.reserve (std::min<std::size_t> (nv, tok.bytesLeft() / 6 + 1));
  for (long v = 0; v < nv; ++v) {
    Eigen::Vector3d vertex;
    for (int k = 0; k < 3; ++k) {
      if (!tok.next (token))
        return fail (error,
                     tok.whereEnd() + "truncated file: vertex " + std::to_string (v) +
                         " of " + std::to_string (nv) + " is missing");
      double value;
      // Finite and within float range: PCL stores vertices as float, and a cast of a
      // larger double is undefined behaviour.
      if (!toDouble (token, value) || !(std::abs (value) <= kMaxCoordinate))
        return fail (error, tok.where() + "bad coordinate '" + token + "'");
      vertex[k] = value;
    }
    soup.vertices.push_back (vertex);
    // Extra per-vertex values (e.g. colours) on the same line are ignored.
    tok.restOfLine();
  }
  soup.polygons.reserve (std::min<std::size_t> (nf, tok.bytesLeft() / 8 + 1));
  for (long f = 0; f < nf; ++f) {
    if (!tok.next (token))
      return fail (error,
                   tok.whereEnd() + "truncated file: face " + std::to_string (f) +
                       " of " + std::to_string (nf) + " is missing");
    long n;
    if (!toLong (token, n) || n < 0)
      return fail (error, tok.where() + "bad polygon size '" + token + "'");
    if (n < 3)
      return fail (error,
                   tok.where() + "face " + std::to_string (f) + " has " +
                       std::to_string (n) + " corners (at least 3 are needed)");
    soup.polygons.emplace_back();
    auto& poly = soup.polygons.back();
    poly.reserve (std::min<std::size_t> (n, tok.bytesLeft() / 2 + 1));
    for (long k = 0; k < n; ++k) {
      if (!tok.next (token))
        return fail (error,
                     tok.whereEnd() + "truncated file: face " + std::to_string (f) +
                         " ends early");
      long idx;
      if (!toLong (token, idx))
        return fail (error, tok.where() + "bad vertex index '" + token + "'");
      if (idx < 0 || idx >= nv)
        return fail (error,
                     tok.where() + "face " + std::to_string (f) +
                         " references vertex " + std::to_string (idx) +
                         " (the file has " + std::to_string (nv) + " vertices)");
      poly.push_back (static_cast<int> (idx));
    }
    tok.restOfLine(); // optional face colour
  }
  return true;
}

} // namespace

bool
parseOFF (const std::string& text,
          PolygonSoup& soup,
          std::string* error,
          const std::string& source_name)
{
  soup = PolygonSoup();
  // A failed parse leaves nothing half-read behind.
  if (parseInto (text, soup, error, source_name))
    return true;
  soup = PolygonSoup();
  return false;
}

bool
readOFF (const std::string& path, PolygonSoup& soup, std::string* error)
{
  std::string text;
  return readWholeFile (path, text, error) && parseOFF (text, soup, error, path);
}

bool
writeOFF (const std::string& path, const PolygonSoup& soup, std::string* error)
{
  std::ostringstream out;
  out << "OFF\n" << soup.vertices.size() << ' ' << soup.polygons.size() << " 0\n";
  out << std::setprecision (17);
  for (const auto& v : soup.vertices)
    out << v[0] << ' ' << v[1] << ' ' << v[2] << '\n';
  for (const auto& p : soup.polygons) {
    out << p.size();
    for (int idx : p)
      out << ' ' << idx;
    out << '\n';
  }
  return writeTextAtomically (path, out.str(), error);
}

} // namespace mesh
} // namespace pcl_mchmm
