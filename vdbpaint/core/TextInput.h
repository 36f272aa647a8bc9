#pragma once
/// @file TextInput.h
/// @brief Reading the project's text inputs (class tables, strokes, event scripts, poses, lists).

#include <istream>

namespace vdbpaint {

/// Skips a UTF-8 byte order mark (EF BB BF) at the current position of @a in, as editors on
/// Windows write one; otherwise it would be part of the first word ("class id '\xEF\xBB\xBF0'").
inline void skipByteOrderMark(std::istream& in)
{
    const std::streampos start = in.tellg();
    char head[3] = {};
    if (in.read(head, 3) && head[0] == '\xEF' && head[1] == '\xBB' && head[2] == '\xBF') return;
    in.clear();
    in.seekg(start);
}

} // namespace vdbpaint
