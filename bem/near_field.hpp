#pragma once
// The near field (SPEC §2.4): which elements lie so close to a target that the FMM's
// point-source sum over their nodes is not accurate enough, and the corrections
// "exact integral minus point sum" for those pairs, assembled once per geometry into a
// sparse matrix that every GMRES matvec adds to the FMM result.
#include <cstdint>
#include <memory>
#include <mrfluid/bem/cell_grid.hpp>
#include <mrfluid/bem/discretization.hpp>
#include <span>
#include <utility>
#include <vector>

namespace mrf::bem {

/// For each target, the elements near it (CSR, elements ascending).
struct NearLists {
  std::vector<std::uint32_t> offset;  ///< size targets + 1
  std::vector<std::uint32_t> element;
  std::span<const std::uint32_t> of(std::size_t t) const {
    return {element.data() + offset[t], element.data() + offset[t + 1]};
  }
};

/// Near pairs at quadrature accuracy `eps`. With `targets_are_nodes`, target i is node i
/// and lists its own element, except that wall nodes leave out the wall (double-layer)
/// segments on their own line: there the potential, all that the integral equations and
/// the flux read of a wall element at a wall node, is exactly zero.
/// `grid`, if given, is a CellGrid over `targets` (any cell size: the lists are the same)
/// searched instead of one built for the call, so that searches at two accuracies over
/// the same nodes build one grid.
/// `without_circles`: leave out every circle element (their near field is exact in the
/// FMM, FmmCircles), own circles included.
NearLists find_near(const BoundaryMesh& mesh, std::span<const complex> targets, double eps,
                    bool targets_are_nodes, const CellGrid* grid = nullptr,
                    bool without_circles = false);
/// How far from its centre element e's point rule errs by more than eps (its near zone).
double near_reach(const Element& e, double eps);
/// The cell side find_near's own grid would have at accuracy `eps`.
double near_cell(const BoundaryMesh& mesh, double eps);

/// Weights (per node of element e) of "exact integral - FMM point sum" at z; `on_node` is
/// the index within e of a target that is one of e's nodes, or -1.
void correction_weights(const BoundaryMesh& mesh, const Element& e, complex z, int on_node,
                        std::span<double> pot, std::span<complex> grad);

/// y[t] += sum over entries of row t of  values . x[col_begin .. col_begin + count).
namespace detail {
/// std::allocator that leaves resized doubles unset: every near-matrix value is written by
/// the (parallel) assembly, so the zero-fill of resize() would be a serial memset of
/// megabytes per solve, with its page faults (1.4 % of the 30 % case's dense phase).
template <class T>
struct uninitialised_allocator : std::allocator<T> {
  template <class U>
  struct rebind {
    using other = uninitialised_allocator<U>;
  };
  template <class U>
  void construct(U* p) noexcept {
    ::new (static_cast<void*>(p)) U;
  }
  template <class U, class... Args>
  void construct(U* p, Args&&... args) {
    ::new (static_cast<void*>(p)) U(std::forward<Args>(args)...);
  }
};
}  // namespace detail

struct NearMatrix {
  std::vector<std::uint32_t> row;  ///< size rows + 1, into the entry arrays
  std::vector<std::uint32_t> col_begin, col_count;
  std::vector<std::size_t> value_offset;
  std::vector<double, detail::uninitialised_allocator<double>> values;
  /// y = A x, on every row.
  void product(std::span<const double> x, std::span<double> y) const;
};

/// The corrections to the quantity each row of the integral equations needs (SPEC
/// §2.2): the normal derivative n . grad at particle nodes, the potential at wall nodes.
NearMatrix assemble_near_matrix(const BoundaryMesh& mesh, const NearLists& near);

}  // namespace mrf::bem
