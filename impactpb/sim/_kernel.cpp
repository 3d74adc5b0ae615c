// impactpb.sim._kernel: the free-flight step of eq. (3) for a batch of robots, in C++.
//
//   M(q) q̈ + C(q, q̇) q̇ + g(q) = τ − D q̇                                        (3)
//
// One step of length h, torque held. Without damping (D = 0) it is classical RK4 of
// q̇ = v, q̈ = ABA(q, v, τ). With damping it is the exponential Runge–Kutta scheme ETDRK4 of
// Cox & Matthews (J. Comput. Phys. 176, 2002) on y = (q, v):
//
//   y' = A y + N(y),   A = [[0, I], [0, L0]],   L0 = −M(q0)⁻¹ D   (frozen at the step start),
//                      N(y) = (0, ABA(q, v, τ − D v) − L0 v),
//
//   a = E(h/2) y + (h/2) Φ1(h/2) N(y)
//   b = E(h/2) y + (h/2) Φ1(h/2) N(a)
//   c = E(h/2) a + (h/2) Φ1(h/2) (2 N(b) − N(y))
//   y ← E(h) y + h [(Φ1 − 3Φ2 + 4Φ3) N(y) + 2 (Φ2 − 2Φ3) (N(a) + N(b)) + (4Φ3 − Φ2) N(c)],
//
// E(t) = exp(tA), Φk(t) = φk(tA), Φk = φk(hA), cheap in the modal coordinates of L0
// (modes()). Why this scheme (stable for any h·d/M, exact for constant forcing, fourth order
// for mild damping): impactpb/sim/kernel.py.
//
// Arrays are C-contiguous float64 (B, n) numpy arrays, checked here; the GIL is released
// during the computation and the rows are shared by OpenMP threads, each with its own
// pinocchio::Data, so a row's arithmetic does not depend on the thread count.
#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>
#include <nanobind/stl/string.h>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <pinocchio/algorithm/aba.hpp>
#include <pinocchio/algorithm/crba.hpp>
#include <pinocchio/algorithm/frames.hpp>
#include <pinocchio/algorithm/kinematics.hpp>
#include <pinocchio/multibody.hpp>
#include <pinocchio/serialization.hpp>

#include <omp.h>

#include <algorithm>
#include <array>
#include <cstdint>
#include <cmath>
#include <limits>
#include <memory>
#include <mutex>
#include <string>
#include <utility>
#include <vector>

namespace nb = nanobind;
using In = nb::ndarray<const double, nb::c_contig, nb::device::cpu>;
using Out = nb::ndarray<double, nb::c_contig, nb::device::cpu>;
using OutBool = nb::ndarray<bool, nb::c_contig, nb::device::cpu>;
using OutInt = nb::ndarray<int64_t, nb::c_contig, nb::device::cpu>;
using OutKind = nb::ndarray<int8_t, nb::c_contig, nb::device::cpu>;
using InBool = nb::ndarray<const bool, nb::c_contig, nb::device::cpu>;
using Vec = Eigen::VectorXd;
using Mat = Eigen::MatrixXd;
using CRow = Eigen::Map<const Vec>;
using Row = Eigen::Map<Vec>;

namespace {

template <class A>
std::string shape_str(const A& a) {
  std::string s = "(";
  for (size_t i = 0; i < a.ndim(); ++i) s += (i ? ", " : "") + std::to_string(a.shape(i));
  return s + (a.ndim() == 1 ? ",)" : ")");
}

// ValueError "q0: expected shape (B, n) = (4, 2), got (4, 3)" unless a is (rows, cols).
template <class A>
void check_shape(const char* name, const A& a, size_t rows, size_t cols, const char* what) {
  if (a.ndim() == 2 && a.shape(0) == rows && a.shape(1) == cols) return;
  throw nb::value_error((std::string(name) + ": expected shape " + what + " = (" +
                         std::to_string(rows) + ", " + std::to_string(cols) + "), got " +
                         shape_str(a)).c_str());
}

// ValueError "memory: expected shape (B, K, n) = (4, 1301, 2), got ..." unless a is (d0, d1, d2).
template <class A>
void check_shape3(const char* name, const A& a, size_t d0, size_t d1, size_t d2,
                  const char* what) {
  if (a.ndim() == 3 && a.shape(0) == d0 && a.shape(1) == d1 && a.shape(2) == d2) return;
  throw nb::value_error((std::string(name) + ": expected shape " + what + " = (" +
                         std::to_string(d0) + ", " + std::to_string(d1) + ", " +
                         std::to_string(d2) + "), got " + shape_str(a)).c_str());
}

// ValueError unless the memory of output `out` is disjoint from that of array `in`.
template <class A, class B>
void check_disjoint(const char* out_name, const A& out, const char* in_name, const B& in) {
  const char* o = reinterpret_cast<const char*>(out.data());
  const char* i = reinterpret_cast<const char*>(in.data());
  if (out.size() && in.size() && o < i + in.nbytes() && i < o + out.nbytes())
    throw nb::value_error((std::string(out_name) + " must not share memory with " + in_name)
                              .c_str());
}

double finite(const char* name, double x) {
  if (!std::isfinite(x)) throw nb::value_error((std::string(name) + " must be finite").c_str());
  return x;
}

// 1/m! for m < 24.
constexpr std::array<double, 24> inverse_factorials() {
  std::array<double, 24> f{};
  f[0] = 1.0;
  for (int m = 1; m < 24; ++m) f[m] = f[m - 1] / m;
  return f;
}
constexpr std::array<double, 24> kInvFact = inverse_factorials();

// φ0(z), …, φK(z) into phi[0..K] for z ≤ 0: φ0(z) = e^z, φ(k+1)(z) = (φk(z) − 1/k!) / z.
// For |z| < 1 the recurrence cancels: φK by its Taylor series Σ_j z^j / (j + K)! (20 terms,
// < 1e-17), then downwards φk = z φ(k+1) + 1/k!, which damps errors; z = 0 gives 1/k!.
template <int K>
void phi_functions(double z, double* phi) {
  static_assert(K + 20 <= 24);
  if (std::abs(z) < 1.0) {
    double s = 0.0;
    for (int j = 19; j >= 0; --j) s = s * z + kInvFact[j + K];
    phi[K] = s;
    for (int k = K - 1; k >= 0; --k) phi[k] = z * phi[k + 1] + kInvFact[k];
  } else {
    phi[0] = std::exp(z);
    for (int k = 0; k < K; ++k) phi[k + 1] = (phi[k] - kInvFact[k]) / z;
  }
}


// ValueError "damping: expected shape (n,) = (6,), got (5,)" unless a is (size,).
template <class A>
void check_vector(const char* name, const A& a, size_t size, const char* what = "") {
  if (a.ndim() == 1 && a.shape(0) == size) return;
  throw nb::value_error((std::string(name) + ": expected shape " + what + "(" +
                         std::to_string(size) + ",), got " + shape_str(a)).c_str());
}

// max(m, |x_i|) over the n values x, NaN-sticky: a NaN in x or in m gives NaN.
double max_abs(const double* x, int n, double m) {
  for (int i = 0; i < n; ++i) {
    const double a = std::abs(x[i]);
    if (!(a <= m) && !std::isnan(m)) m = a;
  }
  return m;
}

// Per-thread accumulators sit this many doubles apart: a cache line (no false sharing).
constexpr size_t kCacheLine = 64 / sizeof(double);

// max(0, x_t) over the threads' accumulators x_t = first[t * stride], NaN-sticky as max_abs.
double max_over_threads(const double* first, size_t stride, int threads) {
  double m = 0.0;
  for (int tid = 0; tid < threads; ++tid) {
    const double x = first[stride * static_cast<size_t>(tid)];
    if (std::isnan(x)) return x;
    m = std::max(m, x);
  }
  return m;
}

// ValueError unless no two of the arrays share memory.
template <class A, size_t N>
void check_all_disjoint(const std::array<const char*, N>& names, const std::array<const A*, N>& a) {
  for (size_t i = 0; i < N; ++i)
    for (size_t j = i + 1; j < N; ++j) check_disjoint(names[j], *a[j], names[i], *a[i]);
}

Vec to_vec(const char* name, const In& a, size_t size) {
  check_vector(name, a, size);
  return CRow(a.data(), static_cast<Eigen::Index>(size));
}

// The constants of a run of native ticks (Kernel.run_ticks): the digital clock and event
// thresholds of SimSettings, the PD gains of eq. (20) (diagonal), the cubic reference of
// Section V (CubicImpactReference, held beyond its duration), the surface (a plane
// f = nᵀ(x − p): surface "plane", a = n, b = p; a sphere f = |x − c| − r: "sphere", a = c,
// b = [r]) and,
// for the repetitive controller (32)-(33), the live numpy buffers of its CycleMemory (all
// B robots), which the ticks read and write exactly as RepetitiveController.torque does.
class TickPlan {
 public:
  TickPlan(int n, double dt, double duration, long ticks, long log_every, double dip_margin,
           double dip_safety, double max_speed, double phase_min, In kv, In kp,
           In coefficients, double ref_duration, const std::string& surface, In a, In b)
      : n(n), dt(dt), duration(duration), ticks(ticks), log_every(log_every),
        dip_margin(dip_margin), dip_safety(dip_safety), max_speed(max_speed),
        phase_min(phase_min),
        ref_duration(ref_duration) {
    if (n < 1) throw nb::value_error("n: expected >= 1");
    if (log_every < 1) throw nb::value_error("log_every: expected >= 1");
    nkv = -to_vec("kv", kv, n);
    nkp = -to_vec("kp", kp, n);
    check_shape("coefficients", coefficients, 4, n, "(4, n)");
    for (int r = 0; r < 4; ++r) c[r] = CRow(coefficients.data() + r * n, n);
    dc2 = 2.0 * c[2];
    dc3 = 3.0 * c[3];
    sphere = surface == "sphere";
    if (!sphere && surface != "plane")
      throw nb::value_error(("surface: expected 'plane' or 'sphere', got '" + surface + "'")
                                .c_str());
    const Vec av = to_vec("a", a, 3), bv = to_vec("b", b, sphere ? 1 : 3);
    for (int i = 0; i < 3; ++i) {
      (sphere ? center : nrm)[i] = av[i];
      if (!sphere) pt[i] = bv[i];
    }
    radius = sphere ? bv[0] : 0.0;
    q_hold = Vec(n);
    Vec v_unused(n);
    cubic(ref_duration, q_hold.data(), v_unused.data());
  }

  void set_memory(double alpha_, In beta_, double mem_dt_, double horizon_, Out memory_,
                  Out record_, Out record_phase_, OutBool recorded_, Out anchor_,
                  OutInt last_) {
    const size_t B = memory_.ndim() == 3 ? memory_.shape(0) : 0;
    const size_t K = memory_.ndim() == 3 ? memory_.shape(1) : 0;
    check_shape3("memory", memory_, B, K, n, "(B, K, n)");
    check_shape3("record", record_, B, K, n, "(B, K, n)");
    check_shape("record_phase", record_phase_, B, K, "(B, K)");
    check_shape("recorded", recorded_, B, K, "(B, K)");
    check_vector("anchor", anchor_, B);
    check_vector("last", last_, B);
    learn = true;
    robots = static_cast<long>(B);
    alpha = alpha_;
    nbeta = -to_vec("beta", beta_, n);  // diagonal β, (n,)
    mem_dt = mem_dt_;
    horizon = horizon_;
    size = static_cast<long>(K);
    memory = memory_, record = record_, record_phase = record_phase_, recorded = recorded_;
    anchor = anchor_, last = last_;
  }

  // q_r, q̇_r of the cubic at phase x (no hold): CubicImpactReference._stacked's Horner.
  void cubic(double x, double* q, double* v) const {
    for (int i = 0; i < n; ++i) {
      q[i] = ((c[3][i] * x + c[2][i]) * x + c[1][i]) * x + c[0][i];
      v[i] = ((0.0 * x + dc3[i]) * x + dc2[i]) * x + c[1][i];
    }
  }

  // CubicImpactReference.evaluate: held at q_r(Td + Ts), q̇_r = 0 beyond the duration.
  void reference(double x, double* q, double* v) const {
    if (x > ref_duration) {
      for (int i = 0; i < n; ++i) q[i] = q_hold[i], v[i] = 0.0;
    } else {
      cubic(x, q, v);
    }
  }

  // CycleMemory.locate of robot b: cycle-anchored nearest index, -1 off the grid.
  long locate(size_t b, double s) const {
    double& a0 = anchor.data()[b];
    int64_t& last_k = last.data()[b];
    if (!(std::isfinite(s) && s <= horizon)) {
      if (std::isnan(a0) && std::isfinite(s)) a0 = s - std::nearbyint(s / mem_dt) * mem_dt;
      last_k = -1;
      return -1;
    }
    double a = a0;
    if (a != a) {
      a = s - std::nearbyint(s / mem_dt) * mem_dt;
      a0 = a;
    }
    const double k = std::nearbyint((s - a) / mem_dt);
    const long idx = (0.0 <= k && k < static_cast<double>(size)) ? static_cast<long>(k) : -1;
    last_k = idx;
    return idx;
  }

  // The controller's torque_limit τ_max (n,) > 0: Controller.torque then saturates τ.
  void set_torque_limit(In limit) {
    tau_max = to_vec("torque_limit", limit, n);
    if (!(tau_max.array() > 0.0).all() || !tau_max.allFinite())
      throw nb::value_error("torque_limit: values must be finite and > 0");
    limited = true;
  }

  // τ of robot b as Controller.torque: the law, then np.clip(τ, −τ_max, τ_max) if limited.
  void torque(size_t b, double s, const double* q, const double* v, const double* qd,
              const double* vd, double* tau) const {
    law(b, s, q, v, qd, vd, tau);
    if (!limited) return;
    for (int i = 0; i < n; ++i) tau[i] = std::min(std::max(tau[i], -tau_max[i]), tau_max[i]);
  }

  // The law of robot b: PassivityPD._torque (diagonal gains), or RepetitiveController._torque
  // with its record writes: the same float operations in the same order.
  void law(size_t b, double s, const double* q, const double* v, const double* qd,
           const double* vd, double* tau) const {
    for (int i = 0; i < n; ++i) {
      tau[i] = (v[i] - vd[i]) * nkv[i];
      const double dq = (q[i] - qd[i]) * nkp[i];
      tau[i] += dq;
    }
    if (!learn) return;
    const long k1 = locate(b, s);
    if (k1 < 0) {
      for (int i = 0; i < n; ++i) tau[i] += 0.0;
      return;
    }
    const long cell = static_cast<long>(b) * size + k1;
    const double* u = memory.data() + cell * n;
    double* inc = record.data() + cell * n;
    for (int i = 0; i < n; ++i) {
      tau[i] += u[i];
      double w = (q[i] - qd[i]) * alpha;
      w += v[i] - vd[i];
      w *= nbeta[i];
      inc[i] = w;
    }
    record_phase.data()[cell] = s;
    recorded.data()[cell] = true;
  }

  // (f, ḟ) of the tip [x, ẋ]: TipGap.from_tips with Plane / Sphere.distance_and_normal
  // (the sphere's normal (x − c)/|x − c|, or e_z at the centre).
  void gap(const double* tip, double& f, double& fd) const {
    if (!sphere) {
      f = (tip[0] - pt[0]) * nrm[0] + (tip[1] - pt[1]) * nrm[1] + (tip[2] - pt[2]) * nrm[2];
      fd = nrm[0] * tip[3] + nrm[1] * tip[4] + nrm[2] * tip[5];
      return;
    }
    const double r[3] = {tip[0] - center[0], tip[1] - center[1], tip[2] - center[2]};
    const double d = std::sqrt(r[0] * r[0] + r[1] * r[1] + r[2] * r[2]);
    f = d - radius;
    fd = d > 0.0 ? r[0] / d * tip[3] + r[1] / d * tip[4] + r[2] / d * tip[5] : tip[5];
  }

  int n;
  double dt, duration;
  long ticks, log_every;
  double dip_margin, dip_safety, max_speed, phase_min;
  Vec nkv, nkp;             // −K_v, −K_p (diagonals)
  std::array<Vec, 4> c;     // cubic coefficients, row r multiplies s^r
  Vec dc2, dc3, q_hold;     // 2 c2, 3 c3; q_r(Td + Ts)
  double ref_duration;
  bool sphere = false;
  double nrm[3] = {}, pt[3] = {};         // the plane's n, p
  double center[3] = {}, radius = 0.0;    // the sphere's c, r
  bool learn = false, limited = false;
  Vec tau_max;  // torque_limit τ_max (n,) when limited
  double alpha = 0.0, mem_dt = 1.0, horizon = 0.0;
  Vec nbeta;  // −β (diagonal)
  long size = 0, robots = 0;  // K grid points, B robots of the memory
  Out memory, record, record_phase, anchor;
  OutBool recorded;
  OutInt last;
};

// The tick rows of the Recorder: t (N,), q, v, τ, q_d, q̇_d (N, B, n), sdf, phase, force
// (N, B), in_contact (N, B) bool, kind (N,) int8.
class TickLog {
 public:
  TickLog(int n, Out t_, Out q_, Out v_, Out tau_, Out qd_, Out vd_, Out sdf_, Out phase_,
          Out force_, OutBool contact_, OutKind kind_)
      : t(t_), q(q_), v(v_), tau(tau_), qd(qd_), vd(vd_), sdf(sdf_), phase(phase_),
        force(force_), contact(contact_), kind(kind_) {
    if (t.ndim() != 1) throw nb::value_error("t: expected a 1-D array");
    cap = t.shape(0);
    robots = q.ndim() == 3 ? q.shape(1) : 0;
    check_shape3("q", q, cap, robots, n, "(N, B, n)");
    check_shape3("v", v, cap, robots, n, "(N, B, n)");
    check_shape3("tau", tau, cap, robots, n, "(N, B, n)");
    check_shape3("q_d", qd, cap, robots, n, "(N, B, n)");
    check_shape3("v_d", vd, cap, robots, n, "(N, B, n)");
    check_shape("sdf", sdf, cap, robots, "(N, B)");
    check_shape("phase", phase, cap, robots, "(N, B)");
    check_shape("force", force, cap, robots, "(N, B)");
    check_shape("in_contact", contact, cap, robots, "(N, B)");
    check_vector("kind", kind, cap);
  }

  size_t cap = 0, robots = 0;
  Out t, q, v, tau, qd, vd, sdf, phase, force;
  OutBool contact;
  OutKind kind;
};

using Arr = Eigen::ArrayXd;

// Scratch of one thread.
struct Workspace {
  pinocchio::Data data;
  // ETDRK4: M(q0) = C Cᵀ, S = C⁻¹ D C⁻ᵀ = U Λ Uᵀ, L0 = −M(q0)⁻¹ D = P diag(−λ) P⁻¹
  Mat C, S, P, Pinv;
  Eigen::SelfAdjointEigenSolver<Mat> eig;
  Eigen::Array<double, Eigen::Dynamic, 5> ph;  // φ0..φ4(−λ_i h), one row per mode i
  Eigen::Array<double, Eigen::Dynamic, 3> pt;  // φ0..φ2(−λ_i h/2)
  Arr lam, w, xa, wa, xb, wb, xc, wc, x1, w1;  // λ; modal states (x̃, w̃) of y_n, a, b, c, y_n+1
  Arr fn, fa, fb, fc, f2;                      // ñ = P⁻¹ N at y_n, a, b, c; 2 ñ_b − ñ_n
  Vec q2, v2, a1, a2, a3, tau_d;               // stage state, RK4 accelerations, τ − D v
  Vec qd, vd;                                  // a native tick's q_d, q̇_d
  Workspace(const pinocchio::Model& m, int n)
      : data(m), C(n, n), S(n, n), P(n, n), Pinv(n, n), eig(n), ph(n, 5), pt(n, 3), lam(n),
        w(n), xa(n), wa(n), xb(n), wb(n), xc(n), wc(n), x1(n), w1(n), fn(n), fa(n), fb(n),
        fc(n), f2(n), q2(n), v2(n), a1(n), a2(n), a3(n), tau_d(n), qd(n), vd(n) {}
};

class Kernel {
 public:
  Kernel(nb::bytes model, long tip_frame, In damping) {
    model_.loadFromString(std::string(model.c_str(), model.size()));
    if (model_.nq != model_.nv)
      throw nb::value_error(("model: needs nq == nv, got nq = " + std::to_string(model_.nq) +
                             ", nv = " + std::to_string(model_.nv)).c_str());
    n_ = model_.nv;
    if (tip_frame < 0 || tip_frame >= static_cast<long>(model_.nframes))
      throw nb::value_error(("tip_frame: expected 0 <= tip_frame < " +
                             std::to_string(model_.nframes) + ", got " +
                             std::to_string(tip_frame)).c_str());
    frame_ = static_cast<pinocchio::FrameIndex>(tip_frame);
    check_vector("damping", damping, n_, "(n,) = ");
    d_ = Vec(n_);
    for (int i = 0; i < n_; ++i) {
      const double d = damping.data()[i];
      if (!(std::isfinite(d) && d >= 0.0))
        throw nb::value_error("damping: values must be finite and >= 0");
      d_[i] = d;
      damped_ = damped_ || d > 0.0;
    }
    reserve(1);
  }

  int n() const { return n_; }

  double step(In q0, In v0, In tau, double h, Out q1, Out v1, Out tip, int threads) {
    const size_t B = batch("q0", q0);
    check_shape("v0", v0, B, n_, "(B, n)");
    check_shape("tau", tau, B, n_, "(B, n)");
    check_shape("q1", q1, B, n_, "(B, n)");
    check_shape("v1", v1, B, n_, "(B, n)");
    check_shape("tip", tip, B, 6, "(B, 6)");
    const std::array<std::pair<const char*, const Out*>, 3> outs{
        {{"q1", &q1}, {"v1", &v1}, {"tip", &tip}}};
    for (const auto& [name, out] : outs) {  // outputs never alias an input, nor each other
      check_disjoint(name, *out, "q0", q0);
      check_disjoint(name, *out, "v0", v0);
      check_disjoint(name, *out, "tau", tau);
    }
    check_all_disjoint<Out, 3>({"v1", "q1", "tip"}, {&v1, &q1, &tip});
    finite("h", h);
    if (threads < 1)
      throw nb::value_error(("threads: expected >= 1, got " + std::to_string(threads)).c_str());
    std::vector<double> vmax(kCacheLine * static_cast<size_t>(threads), 0.0);  // per thread
    {
      nb::gil_scoped_release release;
      std::lock_guard<std::mutex> lock(mutex_);
      rows(B, threads, [&](Workspace& ws, size_t b, int tid) {
        step_row(ws, q0.data() + b * n_, v0.data() + b * n_, tau.data() + b * n_, h,
                 q1.data() + b * n_, v1.data() + b * n_);
        tip_row(ws, q1.data() + b * n_, v1.data() + b * n_, tip.data() + b * 6);
        double& m = vmax[kCacheLine * static_cast<size_t>(tid)];
        m = max_abs(v1.data() + b * n_, n_, m);
      });
    }
    return max_over_threads(vmax.data(), kCacheLine, threads);
  }

  // Ticks k0 <= k < k_end of the B robots (one step per tick) under plan p, as the Python
  // loop runs them, until a tick at which a robot's step may hold an event (or is unarmed):
  // that tick is left half done for Python's event path; see
  // impactpb.sim.kernel.RobotKernel.run_ticks.
  nb::tuple run_ticks(const TickPlan& p, TickLog& log, long k0, long k_end, Out q, Out v,
                      Out q1, Out v1, Out tip, Out tau, In t_last, Out f, Out fd, Out third,
                      Out f1, Out fd1, Out third1, Out margin, OutBool need, InBool armed,
                      long row0, int threads) {
    if (p.n != n_) throw nb::value_error("plan: built for another joint count");
    if (q.ndim() != 2) throw nb::value_error("q: expected shape (B, n)");
    const size_t B = q.shape(0);
    for (const auto& [name, a] : std::array<std::pair<const char*, const Out*>, 5>{
             {{"q", &q}, {"v", &v}, {"q1", &q1}, {"v1", &v1}, {"tau", &tau}}})
      check_shape(name, *a, B, n_, "(B, n)");
    check_shape("tip", tip, B, 6, "(B, 6)");
    for (const auto& [name, a] : std::array<std::pair<const char*, const Out*>, 7>{
             {{"f", &f}, {"fd", &fd}, {"third", &third}, {"f1", &f1}, {"fd1", &fd1},
              {"third1", &third1}, {"margin", &margin}}})
      check_vector(name, *a, B);
    check_vector("t_last", t_last, B);
    check_vector("need", need, B);
    check_vector("armed", armed, B);
    check_all_disjoint<Out, 13>(
        {"q", "v", "q1", "v1", "tip", "tau", "f", "fd", "third", "f1", "fd1", "third1",
         "margin"},
        {&q, &v, &q1, &v1, &tip, &tau, &f, &fd, &third, &f1, &fd1, &third1, &margin});
    if (log.robots != B) throw nb::value_error("log: built for another batch size");
    if (p.learn && p.robots != static_cast<long>(B))
      throw nb::value_error("plan: its memory is for another batch size");
    if (threads < 1)
      throw nb::value_error(("threads: expected >= 1, got " + std::to_string(threads)).c_str());
    if (k0 < 0 || k_end > p.ticks || k0 > k_end)
      throw nb::value_error("expected 0 <= k0 <= k_end <= ticks");
    const long logged = (k_end - 1) / p.log_every - (k0 - 1) / p.log_every +
                        ((k0 == 0) ? 1 : 0);  // multiples of log_every in [k0, k_end)
    if (row0 < 0 || static_cast<size_t>(row0 + logged) > log.cap)
      throw nb::value_error("log: not enough rows reserved");
    long k = k0, row = row0;
    double vmax = std::numeric_limits<double>::quiet_NaN();
    bool diverged = false, partial = false;
    {
      nb::gil_scoped_release release;
      std::lock_guard<std::mutex> lock(mutex_);
      const size_t nB = B * static_cast<size_t>(n_);
      // per-thread accumulators: max |q̇|, events, non-finite f
      const size_t stride = 3 * kCacheLine;
      std::vector<double> acc(stride * static_cast<size_t>(threads));
      const double* tl = t_last.data();
      while (k < k_end) {
        const double t = static_cast<double>(k) * p.dt;
        const double t_end = k == p.ticks - 1 ? p.duration : static_cast<double>(k + 1) * p.dt;
        const double h = t_end - t;
        bool rejected = false;  // the reference rejects a phase: Python runs (and raises)
        for (size_t b = 0; b < B; ++b) rejected = rejected || !(t - tl[b] >= p.phase_min);
        if (rejected) break;
        const bool log_row = k % p.log_every == 0;
        std::fill(acc.begin(), acc.end(), 0.0);
        rows(B, threads, [&](Workspace& ws, size_t b, int tid) {
          const double s = t - tl[b];
          const double *qs = q.data() + b * n_, *vs = v.data() + b * n_;
          double *tq = tau.data() + b * n_, *qn = q1.data() + b * n_, *vn = v1.data() + b * n_;
          p.reference(s, ws.qd.data(), ws.vd.data());
          p.torque(b, s, qs, vs, ws.qd.data(), ws.vd.data(), tq);
          if (log_row) {
            const size_t at = static_cast<size_t>(row) * B + b;
            std::copy(qs, qs + n_, log.q.data() + at * n_);
            std::copy(vs, vs + n_, log.v.data() + at * n_);
            std::copy(tq, tq + n_, log.tau.data() + at * n_);
            std::copy(ws.qd.data(), ws.qd.data() + n_, log.qd.data() + at * n_);
            std::copy(ws.vd.data(), ws.vd.data() + n_, log.vd.data() + at * n_);
            log.sdf.data()[at] = f.data()[b];
            log.phase.data()[at] = s;
            log.force.data()[at] = 0.0;
            log.contact.data()[at] = false;
          }
          step_row(ws, qs, vs, tq, h, qn, vn);
          double* x = tip.data() + b * 6;
          tip_row(ws, qn, vn, x);
          const double f0 = f.data()[b], fd0 = fd.data()[b], th0 = third.data()[b];
          double fe, fde;
          p.gap(x, fe, fde);
          f1.data()[b] = fe, fd1.data()[b] = fde;
          // hermite_third, dip_margin and hermite_lower_bound of impactpb/sim/hermite.py
          const double th = (2.0 * (f0 - fe) + h * (fd0 + fde)) / (h * h * h);
          const double change = std::isnan(th0) ? std::abs(th) : std::abs(th - th0);
          const double mg = p.dip_margin + (p.dip_safety * (h * h * h) / 64.0) * change;
          third1.data()[b] = th, margin.data()[b] = mg;
          bool event = !armed.data()[b];
          if (!(std::isnan(f0) || std::isnan(fe) || std::isnan(fd0) || std::isnan(fde))) {
            const double slope = std::max(-h * fd0, 0.0) + std::max(h * fde, 0.0);
            event = event || std::min(f0, fe) - (4.0 / 27.0) * slope <= mg;
          }
          need.data()[b] = event;
          double* a = acc.data() + stride * static_cast<size_t>(tid);
          a[0] = max_abs(vn, n_, a[0]);  // as step()
          a[1] = a[1] + (event ? 1.0 : 0.0);
          a[2] = a[2] + (fe - fe == 0.0 ? 0.0 : 1.0);
        });
        const double vm = max_over_threads(acc.data(), stride, threads);
        double events = 0.0, unfinite = 0.0;
        for (int tid = 0; tid < threads; ++tid) {
          const double* a = acc.data() + stride * static_cast<size_t>(tid);
          events += a[1], unfinite += a[2];
        }
        if (log_row) {
          log.t.data()[row] = t;
          log.kind.data()[row] = 0;  // ROW_TICK
          ++row;
        }
        vmax = vm;
        if (events > 0.0) {  // Python's event path finishes tick k
          partial = true;
          break;
        }
        std::copy(q1.data(), q1.data() + nB, q.data());
        std::copy(v1.data(), v1.data() + nB, v.data());
        std::copy(f1.data(), f1.data() + B, f.data());
        std::copy(fd1.data(), fd1.data() + B, fd.data());
        std::copy(third1.data(), third1.data() + B, third.data());
        ++k;
        if (!(vm <= p.max_speed && unfinite == 0.0)) {  // _check_divergence
          diverged = true;
          break;
        }
      }
    }
    return nb::make_tuple(k, row - row0, vmax, partial, diverged);
  }

  void tip(In q, In v, Out out) {
    const size_t B = batch("q", q);
    check_shape("v", v, B, n_, "(B, n)");
    check_shape("out", out, B, 6, "(B, 6)");
    check_disjoint("out", out, "q", q);
    check_disjoint("out", out, "v", v);
    nb::gil_scoped_release release;
    std::lock_guard<std::mutex> lock(mutex_);
    rows(B, 1, [&](Workspace& ws, size_t b, int) {
      tip_row(ws, q.data() + b * n_, v.data() + b * n_, out.data() + b * 6);
    });
  }

 private:
  // B of the (B, n) array that sets the batch size.
  size_t batch(const char* name, const In& a) const {
    if (a.ndim() != 2 || a.shape(1) != static_cast<size_t>(n_))
      throw nb::value_error((std::string(name) + ": expected shape (B, n) = (B, " +
                             std::to_string(n_) + "), got " + shape_str(a))
                                .c_str());
    return a.shape(0);
  }

  void reserve(int threads) {
    while (static_cast<int>(work_.size()) < threads)
      work_.push_back(std::make_unique<Workspace>(model_, n_));
  }

  // f(workspace, row, thread id) for every row, on `threads` OpenMP threads.
  template <class F>
  void rows(size_t B, int threads, F&& f) {
    if (threads < 1) threads = 1;
    reserve(threads);
    if (threads == 1 || B < 2) {
      for (size_t b = 0; b < B; ++b) f(*work_[0], b, 0);
      return;
    }
#pragma omp parallel for num_threads(threads) schedule(dynamic, 16)
    for (long b = 0; b < static_cast<long>(B); ++b) {
      const int tid = omp_get_thread_num();
      f(*work_[tid], static_cast<size_t>(b), tid);
    }
  }

  // q̈ = ABA(q, v, τ): eq. (3) with the torque τ (armature included by Pinocchio).
  using CRef = Eigen::Ref<const Vec>;
  const Vec& accel(Workspace& ws, const CRef& q, const CRef& v, const CRef& tau) const {
    return pinocchio::aba(model_, ws.data, q, v, tau, pinocchio::Convention::WORLD);
  }

  void step_row(Workspace& ws, const double* q0, const double* v0, const double* tau,
                double h, double* q1, double* v1) const {
    if (damped_)
      etdrk4_row(ws, CRow(q0, n_), CRow(v0, n_), CRow(tau, n_), h, Row(q1, n_), Row(v1, n_));
    else
      rk4_row(ws, CRow(q0, n_), CRow(v0, n_), CRow(tau, n_), h, Row(q1, n_), Row(v1, n_));
  }

  // D = 0: classical RK4 of q̇ = v, q̈ = ABA(q, v, τ); stage k: (q + c h v_k-1, v + c h a_k-1).
  void rk4_row(Workspace& ws, const CRow& q0, const CRow& v0, const CRow& tau, double h,
               Row qo, Row vo) const {
    const CRow &q = q0, &v = v0, &t = tau;
    Vec &q2 = ws.q2, &v2 = ws.v2;
    ws.a1 = accel(ws, q, v, t);
    q2 = q + 0.5 * h * v;
    v2 = v + 0.5 * h * ws.a1;
    qo = v + 2.0 * v2;  // running Σ of the stage velocities
    ws.a2 = accel(ws, q2, v2, t);
    q2 = q + 0.5 * h * v2;
    v2 = v + 0.5 * h * ws.a2;
    qo += 2.0 * v2;
    ws.a3 = accel(ws, q2, v2, t);
    q2 = q + h * v2;
    v2 = v + h * ws.a3;
    qo += v2;
    const Vec& a4 = accel(ws, q2, v2, t);
    vo = v + (h / 6.0) * (ws.a1 + 2.0 * ws.a2 + 2.0 * ws.a3 + a4);
    qo = q + (h / 6.0) * qo;
  }

  // The modes of L0 = −M(q0)⁻¹ D: with M = C Cᵀ and S = C⁻¹ D C⁻ᵀ = U Λ Uᵀ (symmetric PSD),
  // L0 = −C⁻ᵀ C⁻¹ D = −C⁻ᵀ S Cᵀ = P diag(−λ) P⁻¹, P = C⁻ᵀ U, P⁻¹ = Uᵀ Cᵀ. In x̃ = P⁻¹ (q − q0),
  // w̃ = P⁻¹ v every mode i of y' = A y is the 2 × 2 block B_i = [[0, 1], [0, −λ_i]], whose
  // functions at z = −λ_i t are exp(tB)(x, w) = (x + t φ1(z) w, φ0(z) w) and
  // φk(tB)(0, ñ) = (t φ(k+1)(z) ñ, φk(z) ñ). Returns false if M(q0) is not positive definite.
  bool modes(Workspace& ws, const CRow& q0, double h) const {
    pinocchio::crba(model_, ws.data, q0, pinocchio::Convention::WORLD);
    ws.C = ws.data.M.selfadjointView<Eigen::Upper>();  // CRBA fills the upper triangle
    Eigen::LLT<Eigen::Ref<Mat>> llt(ws.C);            // in place: ws.C's lower part is C
    if (llt.info() != Eigen::Success) return false;
    ws.C.triangularView<Eigen::StrictlyUpper>().setZero();
    const auto C = ws.C.triangularView<Eigen::Lower>();
    ws.P = d_.cwiseSqrt().asDiagonal();
    C.solveInPlace(ws.P);  // C⁻¹ D^½, so S = (C⁻¹ D^½)(C⁻¹ D^½)ᵀ is symmetric by construction
    ws.S.noalias() = ws.P * ws.P.transpose();
    ws.eig.compute(ws.S);
    const Mat& U = ws.eig.eigenvectors();
    ws.lam = ws.eig.eigenvalues().array().max(0.0);
    ws.P = U;
    ws.C.transpose().triangularView<Eigen::Upper>().solveInPlace(ws.P);  // P = C⁻ᵀ U
    ws.Pinv.noalias() = U.transpose() * ws.C.transpose();                // P⁻¹ = Uᵀ Cᵀ
    for (int i = 0; i < n_; ++i) {
      double phi[5];
      phi_functions<4>(-ws.lam[i] * h, phi);
      ws.ph.row(i) = Eigen::Map<const Eigen::Array<double, 1, 5>>(phi);
      phi_functions<2>(-ws.lam[i] * 0.5 * h, phi);
      ws.pt.row(i) = Eigen::Map<const Eigen::Array<double, 1, 3>>(phi);
    }
    return true;
  }

  // ñ = P⁻¹ N(y) = P⁻¹ ABA(q, v, τ − D v) + λ ⊙ w̃ (the damped acceleration minus L0 v).
  void nonlinear(Workspace& ws, const CRef& q, const CRef& v, const Arr& w, const CRow& tau,
                 Arr& f) const {
    ws.tau_d = tau - d_.cwiseProduct(v);
    f = (ws.Pinv * accel(ws, q, v, ws.tau_d)).array() + ws.lam * w;
  }

  // (q, v) = (q0 + P x̃, P w̃), then ñ at it.
  void nonlinear_at(Workspace& ws, const CRow& q0, const Arr& x, const Arr& w, const CRow& tau,
                    Arr& f) const {
    ws.q2 = q0 + ws.P * x.matrix();
    ws.v2.noalias() = ws.P * w.matrix();
    nonlinear(ws, ws.q2, ws.v2, w, tau, f);
  }

  // D ≠ 0: one ETDRK4 step (Cox–Matthews) of eq. (3), mode by mode, x̃ = 0 at the start.
  void etdrk4_row(Workspace& ws, const CRow& q0, const CRow& v0, const CRow& tau, double h,
                  Row qo, Row vo) const {
    if (!modes(ws, q0, h)) {  // M not positive definite: let the NaN show
      qo.setConstant(std::numeric_limits<double>::quiet_NaN());
      vo.setConstant(std::numeric_limits<double>::quiet_NaN());
      return;
    }
    const double t = 0.5 * h;
    const auto e0 = ws.pt.col(0);
    const auto e1 = t * ws.pt.col(1);
    const auto e2 = t * t * ws.pt.col(2);
    // half step from x̃ = 0: (x, w) ← (t φ1 w + t² φ2 ñ, φ0 w + t φ1 ñ), φk at z = −λ h/2
    ws.w = (ws.Pinv * v0).array();
    nonlinear(ws, q0, v0, ws.w, tau, ws.fn);  // N(y_n)
    ws.xa = e1 * ws.w + e2 * ws.fn;
    ws.wa = e0 * ws.w + e1 * ws.fn;
    nonlinear_at(ws, q0, ws.xa, ws.wa, tau, ws.fa);  // N(a)
    ws.xb = e1 * ws.w + e2 * ws.fa;
    ws.wb = e0 * ws.w + e1 * ws.fa;
    nonlinear_at(ws, q0, ws.xb, ws.wb, tau, ws.fb);  // N(b)
    ws.f2 = 2.0 * ws.fb - ws.fn;  // c = E(h/2) a + (h/2) Φ1(h/2) (2 N(b) − N(y_n))
    ws.xc = ws.xa + e1 * ws.wa + e2 * ws.f2;
    ws.wc = e0 * ws.wa + e1 * ws.f2;
    nonlinear_at(ws, q0, ws.xc, ws.wc, tau, ws.fc);  // N(c)
    // y_n+1 = E(h) y_n + h [(Φ1 − 3Φ2 + 4Φ3) N_n + 2 (Φ2 − 2Φ3)(N_a + N_b) + (4Φ3 − Φ2) N_c]
    // with Φk (0, ñ) = (h φ(k+1) ñ, φk ñ), φk at z = −λ h; then back: q = q0 + P x̃, v = P w̃
    const auto p0 = ws.ph.col(0), p1 = ws.ph.col(1), p2 = ws.ph.col(2), p3 = ws.ph.col(3),
               p4 = ws.ph.col(4);
    ws.fa += ws.fb;  // ñ_a + ñ_b
    ws.x1 = h * p1 * ws.w + h * h * ((p2 - 3.0 * p3 + 4.0 * p4) * ws.fn +
                                     2.0 * (p3 - 2.0 * p4) * ws.fa + (4.0 * p4 - p3) * ws.fc);
    ws.w1 = p0 * ws.w + h * ((p1 - 3.0 * p2 + 4.0 * p3) * ws.fn +
                             2.0 * (p2 - 2.0 * p3) * ws.fa + (4.0 * p3 - p2) * ws.fc);
    qo = q0 + ws.P * ws.x1.matrix();
    vo.noalias() = ws.P * ws.w1.matrix();
  }

  // tip = [x, ẋ]: world position and LOCAL_WORLD_ALIGNED linear velocity of the tip frame.
  void tip_row(Workspace& ws, const double* q, const double* v, double* out) const {
    pinocchio::forwardKinematics(model_, ws.data, CRow(q, n_), CRow(v, n_));
    pinocchio::updateFramePlacement(model_, ws.data, frame_);
    Eigen::Map<Eigen::Vector3d> x(out), xd(out + 3);
    x = ws.data.oMf[frame_].translation();
    xd = pinocchio::getFrameVelocity(model_, ws.data, frame_, pinocchio::LOCAL_WORLD_ALIGNED)
             .linear();
  }

  pinocchio::Model model_;
  pinocchio::FrameIndex frame_ = 0;
  int n_ = 0;
  bool damped_ = false;
  Vec d_;  // D (diagonal)
  std::vector<std::unique_ptr<Workspace>> work_;  // work_[k]: OpenMP thread k
  std::mutex mutex_;                              // one call at a time uses work_
};

}  // namespace

NB_MODULE(_kernel, m) {
  m.doc() = "Free-flight step of eq. (3) (ETDRK4 with damping, else RK4), tip kinematics.";
  nb::class_<TickPlan>(m, "TickPlan", "Constants of a run of native ticks (run_ticks).")
      .def(nb::init<int, double, double, long, long, double, double, double, double, In, In, In,
                    double, const std::string&, In, In>(),
           nb::arg("n"), nb::arg("dt"), nb::arg("duration"), nb::arg("ticks"),
           nb::arg("log_every"), nb::arg("dip_margin"), nb::arg("dip_safety"),
           nb::arg("max_speed"),
           nb::arg("phase_min"), nb::arg("kv"), nb::arg("kp"), nb::arg("coefficients"),
           nb::arg("ref_duration"), nb::arg("surface"), nb::arg("a"), nb::arg("b"))
      .def("set_memory", &TickPlan::set_memory, nb::arg("alpha"), nb::arg("beta"),
           nb::arg("dt"), nb::arg("horizon"), nb::arg("memory").noconvert(),
           nb::arg("record").noconvert(), nb::arg("record_phase").noconvert(),
           nb::arg("recorded").noconvert(), nb::arg("anchor").noconvert(),
           nb::arg("last").noconvert(),
           "The repetitive controller's CycleMemory buffers, (B, ...) (read and written).")
      .def("set_torque_limit", &TickPlan::set_torque_limit, nb::arg("limit"),
           "The controller's torque_limit (n,) [N·m]: the torque saturates there.");
  nb::class_<TickLog>(m, "TickLog", "The Recorder's row arrays, (N, B, ...) (written).")
      .def(nb::init<int, Out, Out, Out, Out, Out, Out, Out, Out, Out, OutBool, OutKind>(),
           nb::arg("n"), nb::arg("t").noconvert(), nb::arg("q").noconvert(),
           nb::arg("v").noconvert(), nb::arg("tau").noconvert(), nb::arg("q_d").noconvert(),
           nb::arg("v_d").noconvert(), nb::arg("sdf").noconvert(),
           nb::arg("phase").noconvert(), nb::arg("force").noconvert(),
           nb::arg("in_contact").noconvert(), nb::arg("kind").noconvert());
  nb::class_<Kernel>(m, "Kernel", "Step and tip kinematics of one serialised Pinocchio model.")
      .def(nb::init<nb::bytes, long, In>(), nb::arg("model"), nb::arg("tip_frame"),
           nb::arg("damping"),
           "model: pin.Model.saveToString().encode(); tip_frame: frame index; damping: D (n,).")
      .def_prop_ro("n", &Kernel::n, "Number of joints n.")
      .def("step", &Kernel::step, nb::arg("q0").noconvert(), nb::arg("v0").noconvert(),
           nb::arg("tau").noconvert(), nb::arg("h"), nb::arg("q1").noconvert(),
           nb::arg("v1").noconvert(), nb::arg("tip").noconvert(), nb::arg("threads") = 1,
           "One step of length h (ETDRK4 if damped, else RK4) of every row (B, n) into q1, "
           "v1 and tip (B, 6); "
           "returns max |v1| (NaN if any v1 is NaN).")
      .def("run_ticks", &Kernel::run_ticks, nb::arg("plan"), nb::arg("log"), nb::arg("k0"),
           nb::arg("k_end"), nb::arg("q").noconvert(), nb::arg("v").noconvert(),
           nb::arg("q1").noconvert(), nb::arg("v1").noconvert(), nb::arg("tip").noconvert(),
           nb::arg("tau").noconvert(), nb::arg("t_last").noconvert(), nb::arg("f").noconvert(),
           nb::arg("fd").noconvert(), nb::arg("third").noconvert(), nb::arg("f1").noconvert(),
           nb::arg("fd1").noconvert(), nb::arg("third1").noconvert(),
           nb::arg("margin").noconvert(), nb::arg("need").noconvert(),
           nb::arg("armed").noconvert(), nb::arg("row0"), nb::arg("threads") = 1,
           "Ticks k0 <= k < k_end of the B robots under plan (see RobotKernel.run_ticks); "
           "returns (k, rows, vmax, partial, diverged).")
      .def("tip", &Kernel::tip, nb::arg("q").noconvert(), nb::arg("v").noconvert(),
           nb::arg("out").noconvert(), "out = [x, xdot] (B, 6) of the tip frame at (q, v).");
}
