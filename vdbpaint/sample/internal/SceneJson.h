#pragma once
/// @file SceneJson.h
/// @brief Internal: parses a scene description (the JSON format SyntheticScene.h documents).
/// Not part of the public API; use SyntheticScene::fromJson() instead.

#include "vdbpaint/sample/internal/SceneData.h"

#include <memory>
#include <string>

namespace vdbpaint::sample::internal {

/// The scene @a text describes, its primitives sorted and grouped by instance. @a what (usually
/// the file name) starts every error message, which also names the element ("primitive 3 (box)").
/// @throw InputError for invalid JSON, an unknown primitive or texture type, a missing or invalid
/// field, or an undeclared class.
std::shared_ptr<const SceneData> parseSceneJson(const std::string& text, const std::string& what);

} // namespace vdbpaint::sample::internal
