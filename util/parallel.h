// The renderer's parallel vocabulary over oneTBB: loops over ranges, work that feeds itself,
// per-thread values, run-once initialisation that waiting threads help with, and a cap on the
// threads a piece of work uses. Modules say what runs in parallel here, not how.
#pragma once

#include <tbb/blocked_range.h>
#include <tbb/collaborative_call_once.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_for_each.h>
#include <tbb/task_arena.h>

#include <cstddef>
#include <utility>
#include <vector>

namespace reyes::parallel {

/// f(i) for every i in [begin, end), in any order, on every core.
template <class F>
void forEach(size_t begin, size_t end, F&& f) {
    tbb::parallel_for(begin, end, std::forward<F>(f));
}

/// f(first, last) over consecutive chunks of [begin, end) of about `grain` items.
template <class F>
void forChunks(size_t begin, size_t end, size_t grain, F&& f) {
    tbb::parallel_for(tbb::blocked_range<size_t>(begin, end, grain > 0 ? grain : 1),
                      [&](const tbb::blocked_range<size_t>& r) { f(r.begin(), r.end()); });
}

/// Work that makes more work: f(item, add) for each of `start`, where add(next) queues more.
template <class T, class F>
void feed(std::vector<T> start, F&& f) {
    tbb::parallel_for_each(start.begin(), start.end(), [&](T item, tbb::feeder<T>& feeder) {
        f(item, [&feeder](T next) { feeder.add(std::move(next)); });
    });
}

/// Runs f() on at most `threads` threads (0: all cores).
template <class F>
void withThreads(int threads, F&& f) {
    if (threads > 0) {
        tbb::task_arena arena(threads);
        arena.execute(std::forward<F>(f));
    } else {
        f();
    }
}

/// Runs f() so that a thread waiting on parallel work inside it only takes that work's tasks,
/// never an outer one (which would then run on top of f, with whatever locks f holds).
template <class F>
void isolated(F&& f) {
    tbb::this_task_arena::isolate(std::forward<F>(f));
}

/// A value per thread, made on first use by each.
template <class T>
using PerThread = tbb::enumerable_thread_specific<T>;

/// Initialisation run once; threads that arrive while it runs help with its parallel work.
using OnceFlag = tbb::collaborative_once_flag;
template <class F>
void callOnce(OnceFlag& flag, F&& f) {
    tbb::collaborative_call_once(flag, std::forward<F>(f));
}

}  // namespace reyes::parallel
