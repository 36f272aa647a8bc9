#include "vdbpaint/eval/LabelEvaluation.h"

#include "vdbpaint/scene/ClassTable.h"

#include <openvdb/tree/LeafManager.h>

#include <map>

namespace vdbpaint {

namespace {

using LeafT = openvdb::Int32Tree::LeafNodeType;

struct Counts {
    size_t gt = 0, predicted = 0, correct = 0;
};

/// Counts per class: ids 0..kMaxId (the class table's range) in an array, any other id in a map.
struct Tally {
    std::vector<Counts> table = std::vector<Counts>(ClassTable::kMaxId + 1);
    std::map<int32_t, Counts> other;
    size_t evaluated = 0, covered = 0, correct = 0;

    Counts& at(int32_t id) { return id >= 0 && id <= ClassTable::kMaxId ? table[size_t(id)] : other[id]; }

    void add(const LeafT& truth, const LeafT* guess)
    {
        for (auto it = truth.cbeginValueOn(); it; ++it) {
            const int32_t gt = *it;
            if (gt == 0) continue;
            const openvdb::Index i = it.pos();
            const int32_t label = guess && guess->isValueOn(i) ? guess->getValue(i) : 0;
            ++evaluated;
            ++at(gt).gt;
            if (label == 0) continue;
            ++covered;
            ++at(label).predicted;
            if (label == gt) {
                ++correct;
                ++at(gt).correct;
            }
        }
    }

    void join(const Tally& o)
    {
        for (size_t id = 0; id < table.size(); ++id) {
            table[id].gt += o.table[id].gt;
            table[id].predicted += o.table[id].predicted;
            table[id].correct += o.table[id].correct;
        }
        for (const auto& [id, c] : o.other) {
            Counts& mine = other[id];
            mine.gt += c.gt;
            mine.predicted += c.predicted;
            mine.correct += c.correct;
        }
        evaluated += o.evaluated;
        covered += o.covered;
        correct += o.correct;
    }
};

/// LeafManager::reduce body: tallies each leaf of the ground truth against the leaf of @a guess
/// at the same origin.
struct LeafTally {
    const openvdb::Int32Tree& guess;
    Tally tally;

    explicit LeafTally(const openvdb::Int32Tree& g) : guess(g) {}
    LeafTally(const LeafTally& other, tbb::split) : guess(other.guess) {}
    void operator()(const LeafT& truth, size_t) { tally.add(truth, guess.probeConstLeaf(truth.origin())); }
    void join(const LeafTally& other) { tally.join(other.tally); }
};

/// A copy of @a grid with its active tiles made voxels, so that every active value is in a leaf;
/// null when it has no active tiles.
openvdb::Int32Grid::Ptr voxelizedCopy(const openvdb::Int32Grid& grid)
{
    if (grid.tree().activeTileCount() == 0) return nullptr;
    openvdb::Int32Grid::Ptr copy = grid.deepCopy();
    copy->tree().voxelizeActiveTiles();
    return copy;
}

double ratio(size_t a, size_t b) { return b ? double(a) / double(b) : 0.0; }

} // namespace

LabelScores evaluateLabels(const openvdb::Int32Grid& predicted, const openvdb::Int32Grid& groundTruth)
{
    const openvdb::Int32Grid::Ptr truthCopy = voxelizedCopy(groundTruth), guessCopy = voxelizedCopy(predicted);
    const openvdb::Int32Tree& truthTree = (truthCopy ? *truthCopy : groundTruth).tree();
    const openvdb::Int32Tree& guessTree = (guessCopy ? *guessCopy : predicted).tree();
    LeafTally tallies(guessTree);
    openvdb::tree::LeafManager<const openvdb::Int32Tree>(truthTree).reduce(tallies);
    const Tally& total = tallies.tally;

    LabelScores s;
    s.evaluated = total.evaluated;
    s.covered = total.covered;
    s.correct = total.correct;
    s.overallAccuracy = ratio(s.correct, s.evaluated);
    s.coverage = ratio(s.covered, s.evaluated);
    const auto score = [&](int id, const Counts& c) {
        if (c.gt == 0) return;
        s.classes.push_back({id, c.gt, c.predicted, c.correct, ratio(c.correct, c.gt), ratio(c.correct, c.gt + c.predicted - c.correct)});
    };
    for (const auto& [id, c] : total.other)
        if (id < 0) score(id, c);
    for (size_t id = 0; id < total.table.size(); ++id) score(int(id), total.table[id]);
    for (const auto& [id, c] : total.other)
        if (id > 0) score(id, c);
    for (const ClassScore& c : s.classes) {
        s.classAverageAccuracy += c.accuracy;
        s.meanIoU += c.iou;
    }
    if (!s.classes.empty()) {
        s.classAverageAccuracy /= double(s.classes.size());
        s.meanIoU /= double(s.classes.size());
    }
    return s;
}

} // namespace vdbpaint
