#include "control/ipopt_solver.hpp"

#include <malloc.h>

#include <IpIpoptApplication.hpp>
#include <IpSolveStatistics.hpp>
#include <IpTNLP.hpp>
#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

namespace exodyad::control {

std::mutex& ipopt_mutex() {
  static std::mutex mutex;
  return mutex;
}

void tune_allocator_for_ipopt() {
  // Values large enough that a solve's working set (well under a megabyte here) stays mapped.
  mallopt(M_TRIM_THRESHOLD, 64 << 20);
  mallopt(M_TOP_PAD, 16 << 20);
  mallopt(M_MMAP_THRESHOLD, 32 << 20);
}

namespace {

using Ipopt::Index;
using Ipopt::Number;

// Ipopt treats |bound| >= 1e19 as "no bound" (nlp_lower/upper_bound_inf).
double to_ipopt_bound(double b) {
  if (b == kInf) return 2e19;
  if (b == -kInf) return -2e19;
  return b;
}

// The current problem, viewed as column-major arrays (Eigen's default storage).
struct DenseView {
  const double* H = nullptr;
  const double* c = nullptr;
  const double* x_lo = nullptr;
  const double* x_hi = nullptr;
  const double* A = nullptr;
  const double* a_lo = nullptr;
  const double* a_hi = nullptr;
};

class DenseQpTnlp final : public Ipopt::TNLP {
 public:
  DenseQpTnlp(int n, int m)
      : n_(n), m_(m), x_(n, 0.0), z_l_(n, 0.0), z_u_(n, 0.0), lambda_(m, 0.0) {}

  void set(const DenseView& view) { view_ = view; }
  const std::vector<double>& x() const { return x_; }
  const std::vector<double>& z_lower() const { return z_l_; }
  const std::vector<double>& z_upper() const { return z_u_; }
  const std::vector<double>& lambda() const { return lambda_; }

  bool get_nlp_info(Index& n, Index& m, Index& nnz_jac_g, Index& nnz_h_lag,
                    IndexStyleEnum& index_style) override {
    n = n_;
    m = m_;
    nnz_jac_g = n_ * m_;
    nnz_h_lag = n_ * (n_ + 1) / 2;
    index_style = C_STYLE;
    return true;
  }
  bool get_bounds_info(Index n, Number* x_l, Number* x_u, Index m, Number* g_l,
                       Number* g_u) override {
    for (Index i = 0; i < n; ++i) {
      x_l[i] = to_ipopt_bound(view_.x_lo[i]);
      x_u[i] = to_ipopt_bound(view_.x_hi[i]);
    }
    for (Index j = 0; j < m; ++j) {
      g_l[j] = to_ipopt_bound(view_.a_lo[j]);
      g_u[j] = to_ipopt_bound(view_.a_hi[j]);
    }
    return true;
  }
  bool get_starting_point(Index n, bool init_x, Number* x, bool init_z, Number* z_L, Number* z_U,
                          Index m, bool init_lambda, Number* lambda) override {
    // Cold: x = 0 (Ipopt pushes it inside the bounds). Warm: the stored solution.
    for (Index i = 0; i < n; ++i) {
      if (init_x) x[i] = warm_ ? x_[i] : 0.0;
      if (init_z) {
        z_L[i] = z_l_[i];
        z_U[i] = z_u_[i];
      }
    }
    if (init_lambda) {
      for (Index j = 0; j < m; ++j) lambda[j] = lambda_[j];
    }
    return true;
  }
  bool eval_f(Index n, const Number* x, bool, Number& obj) override {
    double f = 0.0;
    for (Index i = 0; i < n; ++i) {
      double hx = 0.0;
      for (Index k = 0; k < n; ++k) hx += view_.H[i + k * n] * x[k];
      f += x[i] * (0.5 * hx + view_.c[i]);
    }
    obj = f;
    return true;
  }
  bool eval_grad_f(Index n, const Number* x, bool, Number* grad) override {
    for (Index i = 0; i < n; ++i) {
      double g = view_.c[i];
      for (Index k = 0; k < n; ++k) g += view_.H[i + k * n] * x[k];
      grad[i] = g;
    }
    return true;
  }
  bool eval_g(Index n, const Number* x, bool, Index m, Number* g) override {
    for (Index j = 0; j < m; ++j) {
      double s = 0.0;
      for (Index i = 0; i < n; ++i) s += view_.A[j + i * m] * x[i];
      g[j] = s;
    }
    return true;
  }
  bool eval_jac_g(Index n, const Number*, bool, Index m, Index, Index* rows, Index* cols,
                  Number* values) override {
    Index e = 0;
    for (Index j = 0; j < m; ++j) {
      for (Index i = 0; i < n; ++i, ++e) {
        if (values == nullptr) {
          rows[e] = j;
          cols[e] = i;
        } else {
          values[e] = view_.A[j + i * m];
        }
      }
    }
    return true;
  }
  bool eval_h(Index n, const Number*, bool, Number obj_factor, Index, const Number*, bool, Index,
              Index* rows, Index* cols, Number* values) override {
    Index e = 0;  // lower triangle; the constraints are linear and add nothing
    for (Index i = 0; i < n; ++i) {
      for (Index k = 0; k <= i; ++k, ++e) {
        if (values == nullptr) {
          rows[e] = i;
          cols[e] = k;
        } else {
          values[e] = obj_factor * view_.H[i + k * n];
        }
      }
    }
    return true;
  }
  void finalize_solution(Ipopt::SolverReturn, Index n, const Number* x, const Number* z_L,
                         const Number* z_U, Index m, const Number*, const Number* lambda, Number,
                         const Ipopt::IpoptData*, Ipopt::IpoptCalculatedQuantities*) override {
    for (Index i = 0; i < n; ++i) {
      x_[i] = x[i];
      z_l_[i] = z_L[i];
      z_u_[i] = z_U[i];
    }
    for (Index j = 0; j < m; ++j) lambda_[j] = lambda[j];
  }

  void set_warm(bool warm) { warm_ = warm; }

 private:
  int n_, m_;
  DenseView view_;
  bool warm_ = false;
  std::vector<double> x_, z_l_, z_u_, lambda_;
};

}  // namespace

class IpoptCore {
 public:
  IpoptCore(int n, int m, const IpoptOptions& options) : n_(n), m_(m), options_(options) {
    if (options.max_iterations < 1) {
      throw std::invalid_argument("IpoptOptions: max_iterations must be >= 1 (got " +
                                  std::to_string(options.max_iterations) + ")");
    }
    if (!(options.tolerance > 0.0)) {
      throw std::invalid_argument("IpoptOptions: tolerance must be > 0");
    }
    std::lock_guard lock(ipopt_mutex());
    tnlp_ = new DenseQpTnlp(n, m);
    app_ = IpoptApplicationFactory();
    auto opts = app_->Options();
    opts->SetIntegerValue("print_level", 0);
    opts->SetStringValue("sb", "yes");
    opts->SetIntegerValue("max_iter", options.max_iterations);
    opts->SetNumericValue("tol", options.tolerance);
    opts->SetNumericValue("acceptable_tol", options.tolerance);
    opts->SetNumericValue("constr_viol_tol", options.tolerance);
    opts->SetNumericValue("dual_inf_tol", options.tolerance);
    opts->SetNumericValue("compl_inf_tol", options.tolerance);
    // Bounds are relaxed by 1e-8 relative by default, which alone moves a solution on a 100 Nm
    // bound by 1e-6; keep the relaxation far below the agreement we need.
    opts->SetNumericValue("bound_relax_factor", 1e-12);
    opts->SetStringValue("honor_original_bounds", "yes");
    opts->SetStringValue("hessian_constant", "yes");
    opts->SetStringValue("jac_c_constant", "yes");
    opts->SetStringValue("jac_d_constant", "yes");
    opts->SetStringValue("mehrotra_algorithm", "no");
    opts->SetNumericValue("warm_start_bound_push", 1e-6);
    opts->SetNumericValue("warm_start_bound_frac", 1e-6);
    opts->SetNumericValue("warm_start_slack_bound_push", 1e-6);
    opts->SetNumericValue("warm_start_slack_bound_frac", 1e-6);
    opts->SetNumericValue("warm_start_mult_bound_push", 1e-6);
    opts->SetIntegerValue("min_refinement_steps", 0);
    opts->SetIntegerValue("max_refinement_steps", 0);
    if (app_->Initialize("") != Ipopt::Solve_Succeeded) {
      throw std::runtime_error("Ipopt: Initialize failed");
    }
  }
  ~IpoptCore() {
    std::lock_guard lock(ipopt_mutex());
    app_ = nullptr;
    tnlp_ = nullptr;
  }

  QpStatus solve(const DenseView& view, double* x, double* z, double* y, int& iterations) {
    std::lock_guard lock(ipopt_mutex());
    tnlp_->set(view);
    const std::uint64_t structure = structure_of(view);
    const bool warm = options_.warm_start && have_warm_start_ && structure == structure_;
    structure_ = structure;
    auto opts = app_->Options();
    opts->SetStringValue("warm_start_init_point", warm ? "yes" : "no");
    opts->SetNumericValue("mu_init", warm ? 1e-5 : 0.1);
    tnlp_->set_warm(warm);
    const Ipopt::ApplicationReturnStatus rc =
        warm ? app_->ReOptimizeTNLP(tnlp_) : app_->OptimizeTNLP(tnlp_);
    iterations = 0;
    if (Ipopt::IsValid(app_->Statistics())) iterations = app_->Statistics()->IterationCount();
    QpStatus status = QpStatus::kSolverError;
    switch (rc) {
      case Ipopt::Solve_Succeeded:
      case Ipopt::Solved_To_Acceptable_Level:
        status = QpStatus::kOptimal;
        break;
      case Ipopt::Infeasible_Problem_Detected:
        status = QpStatus::kInfeasible;
        break;
      case Ipopt::Maximum_Iterations_Exceeded:
        status = QpStatus::kMaxIterations;
        break;
      default:
        break;
    }
    // Mapping to the shared sign convention: Ipopt's stationarity is
    // grad f + J' lambda - z_L + z_U = 0, ours H x + c = z + A' y.
    const auto& xs = tnlp_->x();
    const auto& zl = tnlp_->z_lower();
    const auto& zu = tnlp_->z_upper();
    const auto& lam = tnlp_->lambda();
    bool finite = true;
    for (int i = 0; i < n_; ++i) {
      x[i] = xs[i];
      z[i] = zl[i] - zu[i];
      finite = finite && std::isfinite(x[i]) && std::isfinite(z[i]);
    }
    for (int j = 0; j < m_; ++j) {
      y[j] = -lam[j];
      finite = finite && std::isfinite(y[j]);
    }
    if (!finite) {
      for (int i = 0; i < n_; ++i) x[i] = z[i] = 0.0;
      for (int j = 0; j < m_; ++j) y[j] = 0.0;
      status = QpStatus::kSolverError;
    }
    // A failed solve poisons the next warm start (docs/libraries.md, Ipopt): go cold after one.
    have_warm_start_ = status == QpStatus::kOptimal;
    return status;
  }

 private:
  // Ipopt sizes its internal spaces by which bounds are finite and which rows are equalities; a
  // warm re-solve must see the same structure.
  std::uint64_t structure_of(const DenseView& v) const {
    std::uint64_t s = 0;
    int bit = 0;
    auto code = [&](double lo, double hi) {
      s |= static_cast<std::uint64_t>(std::isfinite(lo)) << bit++;
      s |= static_cast<std::uint64_t>(std::isfinite(hi)) << bit++;
      s |= static_cast<std::uint64_t>(lo == hi) << bit++;
    };
    for (int i = 0; i < n_; ++i) code(v.x_lo[i], v.x_hi[i]);
    for (int j = 0; j < m_; ++j) code(v.a_lo[j], v.a_hi[j]);
    return s;
  }

  int n_, m_;
  IpoptOptions options_;
  Ipopt::SmartPtr<DenseQpTnlp> tnlp_;
  Ipopt::SmartPtr<Ipopt::IpoptApplication> app_;
  bool have_warm_start_ = false;
  std::uint64_t structure_ = 0;
};

namespace {

template <int N, int M>
QpStatus invalid_or_ok(const DenseQp<N, M>& p) {
  const bool nan_bounds = p.x_lo.hasNaN() || p.x_hi.hasNaN() || p.a_lo.hasNaN() || p.a_hi.hasNaN();
  if (!p.H.allFinite() || !p.c.allFinite() || !p.A.allFinite() || nan_bounds) {
    return QpStatus::kInvalidProblem;
  }
  if ((p.x_lo.array() > p.x_hi.array()).any() || (p.a_lo.array() > p.a_hi.array()).any()) {
    return QpStatus::kInfeasible;
  }
  return QpStatus::kOptimal;
}

template <int N, int M>
void solve_with(IpoptCore& core, const DenseQp<N, M>& p, QpSolution<N, M>& out) {
  out.iterations = 0;
  out.status = invalid_or_ok(p);
  if (out.status != QpStatus::kOptimal) {
    out.x.setZero();
    out.z.setZero();
    out.y.setZero();
    return;
  }
  const DenseView view{p.H.data(), p.c.data(),    p.x_lo.data(), p.x_hi.data(),
                       p.A.data(), p.a_lo.data(), p.a_hi.data()};
  out.status = core.solve(view, out.x.data(), out.z.data(), out.y.data(), out.iterations);
}

}  // namespace

IpoptSolver::IpoptSolver(const IpoptOptions& options)
    : small_(std::make_unique<IpoptCore>(4, 4, options)),
      large_(std::make_unique<IpoptCore>(8, 8, options)) {}

IpoptSolver::~IpoptSolver() = default;

void IpoptSolver::solve(const WeccQp& problem, WeccQpSolution& solution) {
  solve_with(*small_, problem, solution);
}

void IpoptSolver::solve(const ViolationQp& problem, ViolationQpSolution& solution) {
  solve_with(*large_, problem, solution);
}

}  // namespace exodyad::control
