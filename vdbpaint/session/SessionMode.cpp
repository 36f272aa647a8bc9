#include "vdbpaint/session/SessionMode.h"

#include "vdbpaint/core/Error.h"

#include <fmt/format.h>

namespace vdbpaint {

const char* modeName(SessionMode mode)
{
    switch (mode) {
    case SessionMode::Annotate: return "annotate";
    case SessionMode::Train: return "train";
    case SessionMode::Predict: return "predict";
    }
    return "?";
}

SessionMode parseMode(const std::string& name)
{
    for (SessionMode m : {SessionMode::Annotate, SessionMode::Train, SessionMode::Predict})
        if (name == modeName(m)) return m;
    throw InputError(fmt::format("unknown mode '{}' (annotate, train or predict)", name));
}

} // namespace vdbpaint
