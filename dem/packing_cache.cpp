#include "dem/packing_cache.h"

#include <chrono>
#include <deque>
#include <future>
#include <map>
#include <memory>
#include <mutex>
#include <tuple>

namespace dem {

namespace {

// Every field of the spec is in the key: a field added to RandomPackingSpec must be added here.
static_assert(sizeof(RandomPackingSpec) ==
                  sizeof(Vec3) + 5 * sizeof(Real) + 8 + sizeof(std::uint64_t),
              "RandomPackingSpec changed: add the new field to the packing cache's key");
using Key = std::tuple<Real, Real, Real, Real, Real, int, Real, Real, std::uint64_t, Real>;
Key key_of(const RandomPackingSpec& s) {
  return {s.box.x(),
          s.box.y(),
          s.box.z(),
          s.d_min,
          s.d_max,
          static_cast<int>(s.distribution),
          s.lognormal_sigma,
          s.fraction_tolerance,
          s.seed,
          s.top_tilt};
}

struct Entry {
  std::shared_future<std::shared_ptr<const RandomPacking>> packing;
  double build_s = 0;
};

struct Cache {
  std::mutex mutex;
  std::map<Key, std::shared_ptr<Entry>> entries;
  std::deque<Key> order;  // oldest first
  int capacity = 64;
  PackingCacheStats stats;
};

Cache& cache() {
  static Cache c;
  return c;
}

}  // namespace

RandomPacking pack_random_cached(const RandomPackingSpec& spec, const PackingHook& hook) {
  Cache& c = cache();
  const Key key = key_of(spec);
  std::shared_ptr<Entry> entry;
  std::promise<std::shared_ptr<const RandomPacking>> promise;
  {
    std::lock_guard lock(c.mutex);
    if (c.capacity <= 0) {
      ++c.stats.builds;
    } else if (auto it = c.entries.find(key); it != c.entries.end()) {
      entry = it->second;
      ++c.stats.hits;
    } else {
      entry = std::make_shared<Entry>();
      entry->packing = promise.get_future().share();
      c.entries[key] = entry;
      c.order.push_back(key);
      while (static_cast<int>(c.order.size()) > c.capacity) {
        c.entries.erase(c.order.front());
        c.order.pop_front();
      }
      ++c.stats.builds;
      entry.reset();  // this thread builds it
    }
  }
  if (entry) {
    RandomPacking p = *entry->packing.get();  // waits when another thread is building it
    std::lock_guard lock(c.mutex);
    c.stats.saved_s += entry->build_s;
    return p;
  }
  const auto t0 = std::chrono::steady_clock::now();
  std::shared_ptr<const RandomPacking> built;
  try {
    built = std::make_shared<const RandomPacking>(pack_random(spec, hook));
  } catch (...) {
    // Bad specs throw for every caller: drop the entry so the next call throws too.
    std::lock_guard lock(c.mutex);
    c.entries.erase(key);
    promise.set_exception(std::current_exception());
    throw;
  }
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  {
    std::lock_guard lock(c.mutex);
    c.stats.build_s += s;
    if (auto it = c.entries.find(key); it != c.entries.end()) it->second->build_s = s;
  }
  promise.set_value(built);
  return *built;
}

PackingCacheStats packing_cache_stats() {
  std::lock_guard lock(cache().mutex);
  return cache().stats;
}

void clear_packing_cache() {
  Cache& c = cache();
  std::lock_guard lock(c.mutex);
  c.entries.clear();
  c.order.clear();
  c.stats = {};
}

void set_packing_cache_capacity(int packings) {
  Cache& c = cache();
  std::lock_guard lock(c.mutex);
  c.capacity = packings;
  while (static_cast<int>(c.order.size()) > std::max(0, c.capacity)) {
    c.entries.erase(c.order.front());
    c.order.pop_front();
  }
}

}  // namespace dem
