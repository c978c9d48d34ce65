// The crack file format, one crack per line ('#' starts a comment), box units:
//   plane cx cy cz nx ny nz ux uy uz lu lv
//   segment x1 y1 x2 y2 zlo zhi
#ifndef PERICRACK_CRACK_FILE_H
#define PERICRACK_CRACK_FILE_H

#include "geometry/crack_rect.h"

#include <string>
#include <vector>

namespace pericrack {

// Parses one whitespace-separated crack description (words[0] is plane or segment).
// Returns an empty string on success, otherwise the problem.
std::string parse_crack(const std::vector<std::string> &words, CrackRect &out);

// Parses a whole file's text; blank and comment lines are skipped. On failure returns
// "line N: problem" and leaves the cracks read so far in out.
std::string parse_crack_text(const std::string &text, std::vector<CrackRect> &out);

// One line in the file format (full precision, so a written file reproduces the cut exactly).
std::string format_crack(const CrackRect &crack);

}    // namespace pericrack

#endif
