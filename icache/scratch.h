// Reusable per-thread buffers. A record is made millions of times a frame, and its few
// kilobyte-sized vectors (directions, radiance, hits, neighbours) cost more in malloc than in
// use. A Scratch takes a vector from its thread's free list and gives it back, capacity and
// all, when it goes: nested users (the rays of a record whose hits make records of the next
// bounce) each hold their own.
#pragma once

#include <utility>
#include <vector>

namespace icache {

template <class T>
class Scratch {
  public:
    Scratch() {
        auto& pool = freeList();
        if (!pool.empty()) {
            v_ = std::move(pool.back());
            pool.pop_back();
        }
        v_.clear();
    }
    ~Scratch() { freeList().push_back(std::move(v_)); }
    Scratch(const Scratch&) = delete;
    Scratch& operator=(const Scratch&) = delete;
    std::vector<T>& operator*() { return v_; }
    std::vector<T>* operator->() { return &v_; }

  private:
    static std::vector<std::vector<T>>& freeList() {
        thread_local std::vector<std::vector<T>> pool;
        return pool;
    }
    std::vector<T> v_;
};

}  // namespace icache
