#include "vdbpaint/learn/BackgroundTrainer.h"

#include "vdbpaint/core/Error.h"

#include <tbb/task_arena.h>

#include <string>
#include <utility>

namespace vdbpaint {

BackgroundTrainer::BackgroundTrainer(StreamingForest forest, int threads)
    : mSchema(forest.schema()), mThreads(threads), mForest(std::move(forest))
{
    if (threads < 0) throw InputError("BackgroundTrainer: threads must be >= 0");
    mSnapshot = std::make_shared<const StreamingForest>(mForest);
    mThread = std::thread([this] { run(); });
}

BackgroundTrainer::~BackgroundTrainer()
{
    {
        std::lock_guard<std::mutex> lock(mMutex);
        mStop = true;
        mQueue.clear();
    }
    mWork.notify_all();
    mThread.join();
}

void BackgroundTrainer::enqueue(SampleBatch batch)
{
    if (batch.dimension != mSchema.dimension || batch.features.size() != batch.size() * size_t(mSchema.dimension)) {
        throw InputError("BackgroundTrainer::enqueue: batch of dimension " + std::to_string(batch.dimension) +
                                    " with " + std::to_string(batch.features.size()) + " values for " +
                                    std::to_string(batch.size()) + " samples; the forest's dimension is " +
                                    std::to_string(mSchema.dimension));
    }
    {
        std::lock_guard<std::mutex> lock(mMutex);
        if (mError) std::rethrow_exception(std::exchange(mError, nullptr));
        mQueue.push_back(std::move(batch));
    }
    mWork.notify_one();
}

std::shared_ptr<const StreamingForest> BackgroundTrainer::snapshot() const
{
    std::lock_guard<std::mutex> lock(mMutex);
    return mSnapshot;
}

void BackgroundTrainer::waitIdle()
{
    std::unique_lock<std::mutex> lock(mMutex);
    mIdle.wait(lock, [this] { return mQueue.empty() && !mBusy; });
    if (mError) std::rethrow_exception(std::exchange(mError, nullptr));
}

size_t BackgroundTrainer::pending() const
{
    std::lock_guard<std::mutex> lock(mMutex);
    return mQueue.size() + (mBusy ? 1 : 0);
}

size_t BackgroundTrainer::published() const
{
    std::lock_guard<std::mutex> lock(mMutex);
    return mPublished;
}

void BackgroundTrainer::run()
{
    tbb::task_arena arena(mThreads > 0 ? mThreads : tbb::task_arena::automatic);
    for (;;) {
        SampleBatch batch;
        {
            std::unique_lock<std::mutex> lock(mMutex);
            mWork.wait(lock, [this] { return mStop || !mQueue.empty(); });
            if (mStop) return;
            batch = std::move(mQueue.front());
            mQueue.pop_front();
            mBusy = true;
        }
        std::shared_ptr<const StreamingForest> published;
        std::exception_ptr error;
        try {
            arena.execute([&] { mForest.update(batch); });
            published = std::make_shared<const StreamingForest>(mForest);
        } catch (...) {
            error = std::current_exception();
        }
        {
            std::lock_guard<std::mutex> lock(mMutex);
            if (published) {
                mSnapshot = std::move(published);
                ++mPublished;
            }
            if (error && !mError) mError = error;
            mBusy = false;
        }
        mIdle.notify_all();
    }
}

} // namespace vdbpaint
