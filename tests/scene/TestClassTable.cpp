#include "vdbpaint/core/Error.h"
#include "vdbpaint/core/Palette.h"
#include "vdbpaint/scene/ClassTable.h"

#include <gtest/gtest.h>

#include <sstream>

using namespace vdbpaint;

namespace {
ClassTable parse(const std::string& text)
{
    std::istringstream in(text);
    return ClassTable::parse(in, "classes.txt");
}
std::string errorOf(const std::string& text)
{
    try {
        parse(text);
    } catch (const InputError& e) {
        return e.what();
    }
    return "";
}
} // namespace

TEST(ClassTable, ParsesIdsNamesColoursAndComments)
{
    const ClassTable t = parse("# a comment\n1 wall 10 20 30\n\n2 floor # trailing\n0 unlabeled\n");
    ASSERT_EQ(t.size(), 3u);
    EXPECT_EQ(t.find(0)->name, "unlabeled");
    EXPECT_EQ(t.find(1)->color, (std::array<uint8_t, 3>{10, 20, 30}));
    EXPECT_EQ(t.find(2)->color, defaultClassColor(2));
    EXPECT_EQ(t.find("floor")->id, 2);
    EXPECT_EQ(t.maxId(), 2);
    // The metadata text round-trips.
    EXPECT_EQ(parse(t.toText()).toText(), t.toText());
}

TEST(ClassTable, BackgroundIsAlwaysThere)
{
    const ClassTable t = parse("5 mug\n");
    EXPECT_TRUE(t.contains(0));
    EXPECT_TRUE(t.contains(5));
    EXPECT_FALSE(t.contains(1));
}

TEST(ClassTable, BadLinesNameFileAndLine)
{
    EXPECT_NE(errorOf("1 wall\n1 floor\n").find("classes.txt:2"), std::string::npos);
    EXPECT_NE(errorOf("1 wall\n2 wall\n").find("classes.txt:2"), std::string::npos);
    EXPECT_NE(errorOf("x wall\n").find("classes.txt:1"), std::string::npos);
    EXPECT_NE(errorOf("256 big\n").find("0..255"), std::string::npos);
    EXPECT_NE(errorOf("1 wall 1 2\n").find("classes.txt:1"), std::string::npos);
    EXPECT_NE(errorOf("1 wall 1 2 300\n").find("colour"), std::string::npos);
}

TEST(ClassTable, MergingAddsMissingClassesAndNamesConflicts)
{
    ClassTable scene = parse("1 wall\n3 chair\n");
    const ClassTable model = parse("1 wall\n2 table 1 2 3\n3 sofa\n4 chair\n");
    const std::vector<std::string> conflicts = mergeMissingClasses(scene, model, "m.forest");
    ASSERT_EQ(conflicts.size(), 2u);
    EXPECT_EQ(conflicts[0], "id 3 is 'chair' here, 'sofa' in m.forest");
    EXPECT_EQ(conflicts[1], "'chair' is id 3 here, 4 in m.forest");
    ASSERT_TRUE(scene.find(2));
    EXPECT_EQ(scene.find(2)->name, "table");
    EXPECT_EQ(scene.find(2)->color, (std::array<uint8_t, 3>{1, 2, 3}));
    EXPECT_EQ(scene.find(3)->name, "chair") << "the table keeps its own entry";
    EXPECT_FALSE(scene.find(4));
}

TEST(ClassTable, AddTakesTheNextFreeId)
{
    ClassTable t = parse("1 wall\n3 chair\n");
    EXPECT_EQ(t.add("mug"), 2);
    EXPECT_EQ(t.add("lamp"), 4);
    EXPECT_THROW(t.add("wall"), InputError);
    EXPECT_THROW(t.add("two words"), InputError);
}
