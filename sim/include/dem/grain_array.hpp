// Storage for the per-grain arrays that the integration loops stream side by side (integrator.hpp, steps 1–2
// and 5: positions, velocities, spins, forces, torques and the two rebuild reference positions).
//
// Why not plain std::vector: a block this large (N = 20000: 480 kB) is a separate mmap in glibc's malloc, and
// every such block starts at the same offset in its 4 KiB page. Element i of each array then has the same
// address bits 0–11, so it maps to the same L1 cache set (an L1 way is 4 KiB), and a loop that streams seven of
// them through an 8-way cache evicts its own lines. Each GrainArray is instead placed at its own offset in the
// page (its slot): bench, dense N = 20000, steps 1–2 and 5 took 25% less time (integrator.cpp, README "Speed").
// Addresses never enter a result, so this changes no trajectory.
#pragma once
#include <cstddef>
#include <cstdint>
#include <new>
#include <vector>

#include "dem/vec3.hpp"

namespace dem {

template <class T>
struct StaggeredAllocator {
  using value_type = T;
  static constexpr std::size_t kPage = 4096;
  static constexpr std::size_t kStride = 320;  // bytes between slots: 5 cache lines, so 12 slots share no set

  unsigned slot = 0;
  StaggeredAllocator() = default;
  explicit StaggeredAllocator(unsigned s) : slot(s) {}
  template <class U>
  StaggeredAllocator(const StaggeredAllocator<U>& o) : slot(o.slot) {}  // NOLINT: rebinding keeps the slot

  // The block starts at a page boundary; the data at 64 + slot·kStride (mod one page) into it. The word just
  // below the data records the block's start, so any instance frees any block.
  T* allocate(std::size_t n) {
    const std::size_t off = 64 + (slot * kStride) % (kPage - 64);
    char* raw = static_cast<char*>(::operator new (n * sizeof(T) + off, std::align_val_t{kPage}));
    char* data = raw + off;
    reinterpret_cast<char**>(data)[-1] = raw;
    return reinterpret_cast<T*>(data);
  }
  void deallocate(T* p, std::size_t) noexcept {
    ::operator delete (reinterpret_cast<char**>(p)[-1], std::align_val_t{kPage});
  }
  // Blocks are interchangeable between instances (see deallocate); the slot is a placement hint only.
  template <class U>
  bool operator==(const StaggeredAllocator<U>&) const {
    return true;
  }
  using propagate_on_container_move_assignment = std::true_type;
  using propagate_on_container_swap = std::true_type;
};

using GrainArray = std::vector<Vec3, StaggeredAllocator<Vec3>>;

// Slots of the arrays that are streamed together (distinct, so no two share an L1 set).
namespace grain_slot {
inline constexpr unsigned pos = 0, vel = 1, omega = 2, force = 3, torque = 4, pos_at_build = 5, pos_at_active = 6;
}

inline GrainArray grain_array(unsigned slot) { return GrainArray(StaggeredAllocator<Vec3>(slot)); }

// Between a GrainArray and a plain std::vector<Vec3> (file buffers, Carry, Frame): element copies, the target
// keeping its own allocator (slot). Two GrainArrays copy with `=`.
template <class A, class B>
void assign_from(std::vector<Vec3, A>& to, const std::vector<Vec3, B>& from) {
  to.assign(from.begin(), from.end());
}
inline std::vector<Vec3> to_vector(const GrainArray& a) { return {a.begin(), a.end()}; }

}  // namespace dem
