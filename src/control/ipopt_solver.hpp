#pragma once
// Ipopt as WECC's reference solver (the design card's solver), for tests and slow loops.
//
// Measured facts that shape it (docs/libraries.md, Debian's Ipopt 3.11.9 + MUMPS): a warm solve of
// this problem takes about 1-3 ms (so it cannot be the 333 Hz in-loop solver), MUMPS is not
// thread-safe (every Ipopt call in the process goes through one global mutex), a warm start after
// a failed solve can return wrong answers (the next solve after a failure is cold), and declaring
// infeasibility can take hundreds of iterations (max_iter is bounded; WECC treats any failure as
// "solve the minimum-violation problem instead").
//
// One persistent TNLP per problem shape with constant Jacobian and Hessian (constant within a
// solve: the values are re-read on every solve), warm-started from the previous primal and dual
// solution when the constraint structure (finite bounds, equalities) is unchanged.
// Allocates inside Ipopt on every solve: not for allocation-free paths.

#include <memory>
#include <mutex>

#include "control/qp.hpp"

namespace exodyad::control {

struct IpoptOptions {
  int max_iterations = 100;  // bounds the time spent on problems Ipopt finds hard or infeasible
  double tolerance = 1e-11;  // Ipopt's "tol": tight enough to agree with the exact solver to 1e-6
  bool warm_start = true;
};

// The mutex every Ipopt call in this process must hold (MUMPS is not thread-safe).
std::mutex& ipopt_mutex();

// Keeps glibc from returning memory to the kernel after each solve, which made MUMPS re-fault its
// work arrays on every solve (docs/libraries.md). Process-wide; call once at start-up if Ipopt is
// used in a loop.
void tune_allocator_for_ipopt();

class IpoptCore;  // one Ipopt application + TNLP of a fixed shape (ipopt_solver.cpp)

class IpoptSolver final : public QpSolver {
 public:
  explicit IpoptSolver(const IpoptOptions& options = {});
  ~IpoptSolver() override;
  IpoptSolver(const IpoptSolver&) = delete;
  IpoptSolver& operator=(const IpoptSolver&) = delete;

  void solve(const WeccQp& problem, WeccQpSolution& solution) override;
  void solve(const ViolationQp& problem, ViolationQpSolution& solution) override;
  const char* name() const override { return "ipopt"; }

 private:
  std::unique_ptr<IpoptCore> small_;
  std::unique_ptr<IpoptCore> large_;
};

}  // namespace exodyad::control
