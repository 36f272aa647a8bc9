#include "vdbpaint/scene/LabelVotes.h"

#include <tbb/parallel_sort.h>

namespace vdbpaint {

openvdb::Int32Grid::Ptr majorityVoteGrid(std::vector<LabelVote>& votes, const openvdb::math::Transform::Ptr& transform,
                                         const std::string& name)
{
    tbb::parallel_sort(votes.begin(), votes.end());
    openvdb::Int32Grid::Ptr grid = openvdb::Int32Grid::create(0);
    grid->setName(name);
    grid->setTransform(transform);
    openvdb::Int32Grid::Accessor acc = grid->getAccessor();
    for (size_t i = 0; i < votes.size();) {
        // Runs of one id inside the run of one voxel, ids ascending: the first longest run wins.
        int32_t best = 0;
        size_t bestCount = 0, j = i;
        while (j < votes.size() && votes[j].ijk == votes[i].ijk) {
            size_t k = j;
            while (k < votes.size() && votes[k].ijk == votes[j].ijk && votes[k].id == votes[j].id) ++k;
            if (k - j > bestCount) {
                bestCount = k - j;
                best = votes[j].id;
            }
            j = k;
        }
        acc.setValueOn(votes[i].ijk, best);
        i = j;
    }
    return grid;
}

} // namespace vdbpaint
