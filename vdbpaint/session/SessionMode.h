#pragma once
/// @file SessionMode.h
/// @brief The modes of a painting session (PaintSession.h) by name, apart from the session so
/// that the event-script parser needs no more than this.

#include <string>

namespace vdbpaint {

enum class SessionMode { Annotate, Train, Predict };
/// "annotate", "train", "predict"
const char* modeName(SessionMode mode);
/// @throw InputError for another name.
SessionMode parseMode(const std::string& name);

} // namespace vdbpaint
