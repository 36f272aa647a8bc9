#pragma once
/// @file BackgroundTrainer.h
/// @brief Training a StreamingForest on a background thread while the caller keeps predicting.
///
/// @code
/// BackgroundTrainer trainer(StreamingForest(schema, params));
/// trainer.enqueue(std::move(batch));           // returns at once
/// auto forest = trainer.snapshot();            // a consistent forest, usable while training goes on
/// forest->predict(x, n, p);
/// trainer.waitIdle();                          // every queued batch trained and published
/// @endcode
///
/// One std::thread takes queued batches in order and calls StreamingForest::update() on its own
/// forest, one batch per update (batches are never merged, so the sequence of snapshots equals a
/// synchronous forest updated with the same batches in the same order). After each update it
/// publishes a copy (copy-on-publish): snapshot() hands out the latest copy, which stays valid
/// and unchanged for as long as the caller holds it. A copy shares the forest's sample features
/// (see StreamingForest.h, Memory) and costs O(nodes + reservoir ids) time and memory.
///
/// The update runs in its own tbb::task_arena of @c threads threads (0: as many as TBB allows),
/// so it can use every core or be kept to a few, leaving the others to the caller.
///
/// Errors: an exception thrown by an update is kept; the batch is dropped, later batches are
/// still trained, and waitIdle() (or the next enqueue()) rethrows it once.

#include "vdbpaint/learn/StreamingForest.h"

#include <condition_variable>
#include <deque>
#include <exception>
#include <memory>
#include <mutex>
#include <thread>

namespace vdbpaint {

class BackgroundTrainer {
public:
    /// Starts the thread. The first snapshot is a copy of @a forest.
    /// @param threads TBB threads an update may use, 0 for TBB's default, >= 0.
    explicit BackgroundTrainer(StreamingForest forest, int threads = 0);
    /// Discards batches not yet started, lets a running update finish (unpublished), joins.
    ~BackgroundTrainer();
    BackgroundTrainer(const BackgroundTrainer&) = delete;
    BackgroundTrainer& operator=(const BackgroundTrainer&) = delete;

    /// Queues @a batch for training and returns at once.
    /// @throw InputError when its dimension or feature count does not fit the forest
    /// (checked here, on the caller's thread); rethrows a kept update error first.
    void enqueue(SampleBatch batch);

    /// The forest after the latest published update (never null; thread-safe).
    std::shared_ptr<const StreamingForest> snapshot() const;

    /// Blocks until every queued batch has been trained and published; rethrows a kept error.
    void waitIdle();

    size_t pending() const;    ///< batches queued or being trained
    size_t published() const;  ///< updates published since construction

private:
    void run();

    const FeatureSchema mSchema;
    const int mThreads;
    StreamingForest mForest;  ///< touched only by the worker thread after construction

    mutable std::mutex mMutex;
    std::condition_variable mWork;
    std::condition_variable mIdle;
    std::deque<SampleBatch> mQueue;
    bool mBusy = false;
    bool mStop = false;
    size_t mPublished = 0;
    std::exception_ptr mError;
    std::shared_ptr<const StreamingForest> mSnapshot;
    std::thread mThread;  ///< last: started after everything it uses
};

} // namespace vdbpaint
