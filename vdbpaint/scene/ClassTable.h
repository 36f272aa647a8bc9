#pragma once
/// @file ClassTable.h
/// @brief The semantic classes of a volume: id, unique name, display colour.
///
/// File format (also the text stored in a volume's "vdbpaint_classes" metadata): one class a line,
/// `id name [r g b]`, `#` starts a comment, blank lines are ignored. Id 0 is the background class
/// (always present; added as "background" when a file omits it). Ids are 0..255 (the label solver
/// packs class ids into 8 bits); names are unique single words; colours are 0..255 and default to
/// defaultClassColor(id).

#include <array>
#include <cstdint>
#include <filesystem>
#include <iosfwd>
#include <string>
#include <string_view>
#include <vector>

namespace vdbpaint {

struct ClassInfo {
    int id = 0;
    std::string name;
    std::array<uint8_t, 3> color{0, 0, 0}; ///< RGB 0..255
};

class ClassTable {
public:
    static constexpr int kMaxId = 255;

    /// Only the background class (id 0, "background").
    ClassTable();

    /// @param source names the input in error messages ("<source>:<line>: <problem>").
    /// @throw InputError for a malformed line, an id out of range, a duplicate id or name.
    static ClassTable parse(std::istream& in, const std::string& source);
    /// @throw InputError naming the file when it cannot be read or is malformed.
    static ClassTable read(const std::filesystem::path& file);
    /// The table as file text (`id name r g b` lines), as stored in volume metadata.
    std::string toText() const;

    const std::vector<ClassInfo>& classes() const { return mClasses; } ///< sorted by id
    const ClassInfo* find(int id) const;
    /// The display colour of class @a id: the table's, or defaultClassColor(id) for an id not in it.
    std::array<uint8_t, 3> colorOf(int id) const;
    const ClassInfo* find(std::string_view name) const;
    bool contains(int id) const { return find(id) != nullptr; }
    int maxId() const { return mClasses.back().id; }
    size_t size() const { return mClasses.size(); }
    /// Adds a class named @a name with the next free id and its default colour; returns the id.
    /// @throw InputError if the name is taken, not a single word, or no id is left.
    int add(const std::string& name);
    /// Adds @a info, replacing the class that has its id (the background included). @a where
    /// starts error messages ("<where>: <problem>").
    /// @throw InputError if the id is out of range, the name is not one word or another id uses it.
    void insert(ClassInfo info, const std::string& where);

private:
    std::vector<ClassInfo> mClasses;
};

/// Adds to @a table the classes of @a other whose ids it lacks, and returns one line for each
/// class the two disagree on (same id, another name; or a name @a table gives another id), naming
/// @a other's side @a otherName, for a warning. @a table keeps its own entry where they disagree.
std::vector<std::string> mergeMissingClasses(ClassTable& table, const ClassTable& other, const std::string& otherName);

} // namespace vdbpaint
