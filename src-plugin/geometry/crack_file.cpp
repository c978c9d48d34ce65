#include "geometry/crack_file.h"

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <sstream>

namespace pericrack {

namespace {

bool to_number(const std::string &s, double &v)
{
  const char *b = s.c_str();
  char *e = nullptr;
  errno = 0;
  v = std::strtod(b, &e);
  return e != b && *e == '\0' && errno != ERANGE && std::isfinite(v);
}

}    // namespace

std::string parse_crack(const std::vector<std::string> &w, CrackRect &out)
{
  if (w.empty()) return "empty crack description";
  const size_t want = w[0] == "plane" ? 12 : (w[0] == "segment" ? 7 : 0);
  if (want == 0) return "unknown crack kind '" + w[0] + "' (expected plane or segment)";
  if (w.size() != want)
    return w[0] + " needs " + std::to_string(want - 1) + " numbers, got " + std::to_string(w.size() - 1);
  double v[11];
  for (size_t k = 1; k < want; k++)
    if (!to_number(w[k], v[k - 1])) return "'" + w[k] + "' is not a finite number";
  if (w[0] == "plane")
    return make_plane(Vec3(v[0], v[1], v[2]), Vec3(v[3], v[4], v[5]), Vec3(v[6], v[7], v[8]), v[9],
                      v[10], out);
  return make_segment(v[0], v[1], v[2], v[3], v[4], v[5], out);
}

std::string parse_crack_text(const std::string &text, std::vector<CrackRect> &out)
{
  // a crack file is text: a NUL or another control byte means a binary file
  for (size_t k = 0; k < text.size(); k++) {
    const unsigned char c = static_cast<unsigned char>(text[k]);
    if (c == 0 || (c < 32 && c != '\n' && c != '\r' && c != '\t'))
      return "is not a text file (control byte " + std::to_string(c) + " at offset " + std::to_string(k) + ")";
  }
  std::istringstream in(text);
  std::string line;
  for (int lineno = 1; std::getline(in, line); lineno++) {
    const size_t hash = line.find('#');
    if (hash != std::string::npos) line.erase(hash);
    std::istringstream ws(line);
    std::vector<std::string> words;
    for (std::string w; ws >> w;) words.push_back(w);
    if (words.empty()) continue;
    CrackRect k;
    const std::string err = parse_crack(words, k);
    if (!err.empty()) return "line " + std::to_string(lineno) + ": " + err;
    out.push_back(k);
  }
  return "";
}

std::string format_crack(const CrackRect &k)
{
  std::string line = k.is_segment ? "segment" : "plane";
  char buf[32];
  for (int i = 0; i < (k.is_segment ? 6 : 11); i++) {
    std::snprintf(buf, sizeof(buf), " %.17g", k.args[i]);
    line += buf;
  }
  return line;
}

}    // namespace pericrack
