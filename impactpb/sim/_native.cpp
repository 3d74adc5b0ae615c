// Native hot paths of impactpb's simulator.
//
// step/step_gap: one call integrates one RK4 step of q̈ = ABA(q, q̇, τ − D q̇) (eq. (3))
// with Pinocchio's C++ ABA (WORLD convention, the variant pin.aba and pin.abaInParallel
// run), so that the four ABA calls of a step cost one Python call instead of four plus ~20
// numpy operations. The arithmetic is element for element that of
// impactpb.sim.integrate.SingleRK4 (compiled with -ffp-contract=off, no FMA), so both back
// ends give bitwise identical free flight.
// batch_step_gap: the same step, tip gap and event test for every robot of a batch
// (OpenMP). impact: the impact law of eq. (6). touch: first-touch page faults of a log.
//
// The model arrives as Pinocchio's own serialisation (pin.Model.saveToString()), so this
// module never touches a boost.python object.
#define PY_SSIZE_T_CLEAN
#include <Python.h>

#include <pinocchio/algorithm/aba.hpp>
#include <pinocchio/algorithm/crba.hpp>
#include <pinocchio/algorithm/jacobian.hpp>
#include <pinocchio/algorithm/frames.hpp>
#include <pinocchio/algorithm/kinematics.hpp>
#include <Eigen/Cholesky>
#include <pinocchio/multibody.hpp>
#include <pinocchio/serialization.hpp>

#include <omp.h>

#include <cmath>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace {

using Vec = Eigen::VectorXd;
using Map = Eigen::Map<Vec>;
using CMap = Eigen::Map<const Vec>;

// Scratch of one thread: a pin.Data and the RK4 stage vectors.
struct Workspace {
  pinocchio::Data data;
  Vec tau_eff, x2, x3, x4, k1, k2, k3, k4, w, x0, x1;
  double tip[6] = {0.0, 0.0, 0.0, 0.0, 0.0, 0.0};
  pinocchio::Data::Matrix6x jac;  // frame Jacobian of impact()

  Workspace(const pinocchio::Model& model, int n) : data(model), jac(6, n) {
    jac.setZero();
    tau_eff = Vec::Zero(n);
    for (Vec* v : {&x2, &x3, &x4, &k1, &k2, &k3, &k4, &w, &x0, &x1}) *v = Vec::Zero(2 * n);
  }
};

struct Stepper {
  pinocchio::Model model;
  // work[0]: the single-robot calls and thread 0 of a batch call; work[k]: thread k
  // (unique_ptr: a Workspace never moves once its Data is built)
  std::vector<std::unique_ptr<Workspace>> work;
  int n = 0;
  bool damped = false;
  long frame = -1;       // tip frame of gap(); -1: not set
  bool plane = false;    // gap() also evaluates the plane n . x + c
  double pn[4] = {0.0, 0.0, 0.0, 0.0};
  Vec damping;

  explicit Stepper(const std::string& serialized) {
    model.loadFromString(serialized);
    n = model.nv;
    damping = Vec::Zero(n);
    work.push_back(std::make_unique<Workspace>(model, n));
  }

  // Scratch for ``threads`` threads (the batch call).
  void reserve(int threads) {
    while (static_cast<int>(work.size()) < threads)
      work.push_back(std::make_unique<Workspace>(model, n));
  }

  // q̈ at (x = [q | q̇]) into the second half of k; the first half of k receives q̇.
  void accel(Workspace& ws, const double* x, const double* tau, Vec& k) const {
    CMap q(x, n), v(x + n, n);
    CMap t(tau, n);
    if (damped) {
      for (int i = 0; i < n; ++i) ws.tau_eff[i] = t[i] - damping[i] * v[i];
      pinocchio::aba(model, ws.data, q, v, ws.tau_eff, pinocchio::Convention::WORLD);
    } else {
      pinocchio::aba(model, ws.data, q, v, t, pinocchio::Convention::WORLD);
    }
    for (int i = 0; i < n; ++i) {
      k[i] = v[i];
      k[n + i] = ws.data.ddq[i];
    }
  }

  // Same operation order as SingleRK4.step: s.x = (k * c) + x0 ; w = ((k2 + k3) * 2 ...).
  void step(Workspace& ws, const double* x0, const double* tau, double h, double* x1,
            double* a1_out) const {
    const int m = 2 * n;
    const double half = 0.5 * h;
    accel(ws, x0, tau, ws.k1);
    for (int i = 0; i < m; ++i) ws.x2[i] = ws.k1[i] * half + x0[i];
    accel(ws, ws.x2.data(), tau, ws.k2);
    for (int i = 0; i < m; ++i) ws.x3[i] = ws.k2[i] * half + x0[i];
    accel(ws, ws.x3.data(), tau, ws.k3);
    for (int i = 0; i < m; ++i) ws.x4[i] = ws.k3[i] * h + x0[i];
    accel(ws, ws.x4.data(), tau, ws.k4);
    const double sixth = h / 6.0;
    for (int i = 0; i < m; ++i) {
      double s = ws.k2[i] + ws.k3[i];
      s = s + s;
      s = s + ws.k1[i];
      s = s + ws.k4[i];
      s = s * sixth;
      x1[i] = x0[i] + s;
    }
    if (a1_out != nullptr)
      for (int i = 0; i < n; ++i) a1_out[i] = ws.k1[n + i];
  }

  // Tip position and LOCAL_WORLD_ALIGNED linear velocity at x = [q | q̇] into out[0:6]:
  // the calls of impactpb.sim.kinematics.TipGap (forwardKinematics, updateFramePlacement,
  // getFrameVelocity), so the numbers are the same. With a plane, (f, ḟ) in the operation
  // order of TipGap's float arithmetic: n0 x0 + n1 x1 + n2 x2 + c and n0 y0 + n1 y1 + n2 y2.
  void gap(Workspace& ws, const double* x, double* out, double& f, double& fd) const {
    CMap q(x, n), v(x + n, n);
    const auto fid = static_cast<pinocchio::FrameIndex>(frame);
    pinocchio::forwardKinematics(model, ws.data, q, v);
    const auto& p = pinocchio::updateFramePlacement(model, ws.data, fid).translation();
    const pinocchio::Motion vel =
        pinocchio::getFrameVelocity(model, ws.data, fid, pinocchio::LOCAL_WORLD_ALIGNED);
    const auto& lin = vel.linear();
    for (int i = 0; i < 3; ++i) {
      out[i] = p[i];
      out[3 + i] = lin[i];
    }
    if (plane) {
      double a = pn[0] * out[0];
      a = a + pn[1] * out[1];
      a = a + pn[2] * out[2];
      f = a + pn[3];
      double b = pn[0] * out[3];
      b = b + pn[1] * out[4];
      fd = b + pn[2] * out[5];
    }
  }
};

const char* kCapsule = "impactpb.sim._native.Stepper";

void destroy(PyObject* capsule) {
  delete static_cast<Stepper*>(PyCapsule_GetPointer(capsule, kCapsule));
}

Stepper* unwrap(PyObject* obj) {
  return static_cast<Stepper*>(PyCapsule_GetPointer(obj, kCapsule));
}

// create(serialized: bytes, damping_address: int) -> capsule
PyObject* create(PyObject*, PyObject* args) {
  const char* buf = nullptr;
  Py_ssize_t len = 0;
  if (!PyArg_ParseTuple(args, "y#", &buf, &len)) return nullptr;
  Stepper* s = nullptr;
  try {
    s = new Stepper(std::string(buf, static_cast<size_t>(len)));
  } catch (const std::exception& e) {
    PyErr_Format(PyExc_ValueError, "cannot load the Pinocchio model: %s", e.what());
    return nullptr;
  }
  return PyCapsule_New(s, kCapsule, destroy);
}

// set_damping(capsule, d0, d1, ...) from a tuple of floats
PyObject* set_damping(PyObject*, PyObject* args) {
  PyObject* cap = nullptr;
  PyObject* seq = nullptr;
  if (!PyArg_ParseTuple(args, "OO", &cap, &seq)) return nullptr;
  Stepper* s = unwrap(cap);
  if (s == nullptr) return nullptr;
  PyObject* fast = PySequence_Fast(seq, "damping must be a sequence");
  if (fast == nullptr) return nullptr;
  if (PySequence_Fast_GET_SIZE(fast) != s->n) {
    Py_DECREF(fast);
    PyErr_SetString(PyExc_ValueError, "damping has the wrong length");
    return nullptr;
  }
  s->damped = false;
  for (int i = 0; i < s->n; ++i) {
    s->damping[i] = PyFloat_AsDouble(PySequence_Fast_GET_ITEM(fast, i));
    if (s->damping[i] != 0.0) s->damped = true;
  }
  Py_DECREF(fast);
  if (PyErr_Occurred()) return nullptr;
  Py_RETURN_NONE;
}

// step(capsule, x0_address, tau_address, h, x1_address, a1_address_or_0) -> None
// The addresses are those of contiguous float64 buffers (numpy .ctypes.data) that the
// caller keeps alive: x0 and x1 hold 2n numbers [q | q̇], tau and a1 n numbers.
PyObject* step(PyObject*, PyObject* const* args, Py_ssize_t nargs) {
  if (nargs != 6) {
    PyErr_SetString(PyExc_TypeError, "step expects 6 arguments");
    return nullptr;
  }
  Stepper* s = unwrap(args[0]);
  if (s == nullptr) return nullptr;
  auto* x0 = static_cast<const double*>(PyLong_AsVoidPtr(args[1]));
  auto* tau = static_cast<const double*>(PyLong_AsVoidPtr(args[2]));
  const double h = PyFloat_AsDouble(args[3]);
  auto* x1 = static_cast<double*>(PyLong_AsVoidPtr(args[4]));
  auto* a1 = static_cast<double*>(PyLong_AsVoidPtr(args[5]));
  if (PyErr_Occurred()) return nullptr;
  s->step(*s->work[0], x0, tau, h, x1, a1);
  Py_RETURN_NONE;
}

// set_tip(capsule, frame_id, plane) with plane None or a tuple (n0, n1, n2, c)
PyObject* set_tip(PyObject*, PyObject* args) {
  PyObject* cap = nullptr;
  long frame = -1;
  PyObject* plane = nullptr;
  if (!PyArg_ParseTuple(args, "OlO", &cap, &frame, &plane)) return nullptr;
  Stepper* s = unwrap(cap);
  if (s == nullptr) return nullptr;
  if (frame < 0 || frame >= static_cast<long>(s->model.nframes)) {
    PyErr_SetString(PyExc_ValueError, "frame index out of range");
    return nullptr;
  }
  s->frame = frame;
  s->plane = false;
  if (plane != Py_None) {
    if (!PyArg_ParseTuple(plane, "dddd", &s->pn[0], &s->pn[1], &s->pn[2], &s->pn[3]))
      return nullptr;
    s->plane = true;
  }
  Py_RETURN_NONE;
}

// max(a, vmax) where a NaN on either side gives NaN (and stays NaN: the divergence test).
double fold_nan_max(double a, double vmax) {
  if (std::isnan(vmax)) return vmax;
  return (a <= vmax) ? vmax : a;  // a NaN a fails the comparison: it is taken
}

// The largest |v_i| of the n speeds at v folded into vmax, NaN-sticky (see fold_nan_max).
double fold_vmax(const double* v, int n, double vmax) {
  for (int i = 0; i < n && !std::isnan(vmax); ++i) vmax = fold_nan_max(std::fabs(v[i]), vmax);
  return vmax;
}

// The result of gap()/step_gap(): (f, ḟ) with a plane, else None (the tip is in out).
PyObject* gap_result(Stepper* s, double f, double fd) {
  if (!s->plane) Py_RETURN_NONE;
  return Py_BuildValue("(dd)", f, fd);
}

// The stepper of a gap()/step_gap() call with ``expected`` arguments and a tip set, else
// nullptr with the Python error set.
Stepper* tip_stepper(PyObject* const* args, Py_ssize_t nargs, Py_ssize_t expected,
                     const char* name) {
  if (nargs != expected) {
    PyErr_Format(PyExc_TypeError, "%s expects %zd arguments", name, expected);
    return nullptr;
  }
  Stepper* s = unwrap(args[0]);
  if (s != nullptr && s->frame < 0) {
    PyErr_SetString(PyExc_RuntimeError, "set_tip was not called");
    return nullptr;
  }
  return s;
}

// gap(capsule, x_address, out_address) -> (f, ḟ) | None
PyObject* gap(PyObject*, PyObject* const* args, Py_ssize_t nargs) {
  Stepper* s = tip_stepper(args, nargs, 3, "gap");
  if (s == nullptr) return nullptr;
  auto* x = static_cast<const double*>(PyLong_AsVoidPtr(args[1]));
  auto* out = static_cast<double*>(PyLong_AsVoidPtr(args[2]));
  if (PyErr_Occurred()) return nullptr;
  double f = 0.0, fd = 0.0;
  s->gap(*s->work[0], x, out, f, fd);
  return gap_result(s, f, fd);
}

// step_gap(capsule, x0, tau, h, x1, a1_or_0, out) -> (f, ḟ, max |q̇|): step() then gap(x1);
// without a plane f = ḟ = NaN and the caller evaluates its surface at the tip in out.
PyObject* step_gap(PyObject*, PyObject* const* args, Py_ssize_t nargs) {
  Stepper* s = tip_stepper(args, nargs, 7, "step_gap");
  if (s == nullptr) return nullptr;
  auto* x0 = static_cast<const double*>(PyLong_AsVoidPtr(args[1]));
  auto* tau = static_cast<const double*>(PyLong_AsVoidPtr(args[2]));
  const double h = PyFloat_AsDouble(args[3]);
  auto* x1 = static_cast<double*>(PyLong_AsVoidPtr(args[4]));
  auto* a1 = static_cast<double*>(PyLong_AsVoidPtr(args[5]));
  auto* out = static_cast<double*>(PyLong_AsVoidPtr(args[6]));
  if (PyErr_Occurred()) return nullptr;
  s->step(*s->work[0], x0, tau, h, x1, a1);
  double f = std::nan(""), fd = std::nan("");
  s->gap(*s->work[0], x1, out, f, fd);
  // largest |q̇_i| of the end state, NaN if any q̇_i is NaN (the divergence test)
  return Py_BuildValue("(ddd)", f, fd, fold_vmax(x1 + s->n, s->n, 0.0));
}

// batch_step_gap(capsule, threads, B, q0, v0, tau, h, q1, v1, f0, fd0, f1, fd1, tip,
//                h1max, margin, need) -> (max |q̇|, robots needing the event path)
//
// One RK4 step of every robot of a batch (the arithmetic of step(), row b of the (B, n)
// row-major buffers q0, v0, tau into q1, v1), then the tip of every end state (tip: a
// (B, 6) buffer [x | ẋ] or 0). With a plane, f1/fd1 (B,) receive (f, ḟ) at the end states
// (gap()'s arithmetic) and need (B,) bytes the Hermite test of
// impactpb.sim.events.hermite_lower_bound_batch against f0/fd0 at the starts:
//   need[b] = min(f0, f1) - h1max (max(-h fd0, 0) + max(h fd1, 0)) <= margin
// (false when any of the four is NaN, as numpy's NaN-propagating version); without a plane
// f0, fd0, f1, fd1, need are not touched and the count is 0.
// The robots are shared among ``threads`` OpenMP threads in chunks (dynamic schedule: a
// descheduled thread delays at most its current chunk), with the GIL released. Every robot
// gets the arithmetic of a single step() call, so any thread count gives the same bits.
PyObject* batch_step_gap(PyObject*, PyObject* const* args, Py_ssize_t nargs) {
  Stepper* s = tip_stepper(args, nargs, 17, "batch_step_gap");
  if (s == nullptr) return nullptr;
  const long threads_arg = PyLong_AsLong(args[1]);
  const Py_ssize_t batch = PyLong_AsSsize_t(args[2]);
  auto* q0 = static_cast<const double*>(PyLong_AsVoidPtr(args[3]));
  auto* v0 = static_cast<const double*>(PyLong_AsVoidPtr(args[4]));
  auto* tau = static_cast<const double*>(PyLong_AsVoidPtr(args[5]));
  const double h = PyFloat_AsDouble(args[6]);
  auto* q1 = static_cast<double*>(PyLong_AsVoidPtr(args[7]));
  auto* v1 = static_cast<double*>(PyLong_AsVoidPtr(args[8]));
  auto* f0 = static_cast<const double*>(PyLong_AsVoidPtr(args[9]));
  auto* fd0 = static_cast<const double*>(PyLong_AsVoidPtr(args[10]));
  auto* f1 = static_cast<double*>(PyLong_AsVoidPtr(args[11]));
  auto* fd1 = static_cast<double*>(PyLong_AsVoidPtr(args[12]));
  auto* tip = static_cast<double*>(PyLong_AsVoidPtr(args[13]));
  const double h1max = PyFloat_AsDouble(args[14]);
  const double margin = PyFloat_AsDouble(args[15]);
  auto* need = static_cast<unsigned char*>(PyLong_AsVoidPtr(args[16]));
  if (PyErr_Occurred()) return nullptr;
  if (threads_arg < 1 || batch < 0) {
    PyErr_SetString(PyExc_ValueError, "threads must be >= 1 and B >= 0");
    return nullptr;
  }
  const int threads = static_cast<int>(threads_arg);
  const int n = s->n;
  const bool plane = s->plane;
  s->reserve(threads);
  const Stepper& st = *s;

  // one robot on the scratch of thread tid; its max |q̇| folded into vmax, its test into
  // needed (thread-local accumulators: shared ones would bounce a cache line per robot)
  auto robot = [&](Py_ssize_t b, int tid, double& vmax, long& needed) {
    Workspace& ws = *st.work[static_cast<size_t>(tid)];
    const Py_ssize_t row = b * n;
    for (int i = 0; i < n; ++i) {
      ws.x0[i] = q0[row + i];
      ws.x0[n + i] = v0[row + i];
    }
    st.step(ws, ws.x0.data(), tau + row, h, ws.x1.data(), nullptr);
    for (int i = 0; i < n; ++i) {
      q1[row + i] = ws.x1[i];
      v1[row + i] = ws.x1[n + i];
    }
    double* out = tip != nullptr ? tip + 6 * b : ws.tip;
    double f = 0.0, fd = 0.0;
    st.gap(ws, ws.x1.data(), out, f, fd);
    vmax = fold_vmax(ws.x1.data() + n, n, vmax);
    if (plane) {
      f1[b] = f;
      fd1[b] = fd;
      const double a = f0[b], ad = fd0[b];
      bool hit = false;
      if (!(std::isnan(a) || std::isnan(ad) || std::isnan(f) || std::isnan(fd))) {
        double m0 = (-h) * ad;
        m0 = m0 > 0.0 ? m0 : 0.0;
        double m1 = h * fd;
        m1 = m1 > 0.0 ? m1 : 0.0;
        double slope = m0 + m1;
        slope = slope * h1max;
        const double low = a < f ? a : f;
        hit = low - slope <= margin;
      }
      need[b] = hit ? 1 : 0;
      needed += hit ? 1 : 0;
    }
  };

  double vmax = 0.0;
  long needed = 0;
  Py_BEGIN_ALLOW_THREADS
  if (threads == 1) {
    for (Py_ssize_t b = 0; b < batch; ++b) robot(b, 0, vmax, needed);
  } else {
#pragma omp parallel num_threads(threads)
    {
      const int tid = omp_get_thread_num();
      double my_vmax = 0.0;
      long my_needed = 0;
#pragma omp for schedule(dynamic, 16) nowait
      for (Py_ssize_t b = 0; b < batch; ++b) robot(b, tid, my_vmax, my_needed);
#pragma omp critical
      {
        vmax = fold_nan_max(my_vmax, vmax);
        needed += my_needed;
      }
    }
  }
  Py_END_ALLOW_THREADS
  return Py_BuildValue("(dl)", vmax, needed);
}

// impact(capsule, x_address, normal_address_or_0, e, contact_tol, singular_tol, out_address)
//   -> status
// The Newton impact law of eq. (6) at x = [q | q̇⁻] (the physics of
// impactpb.impact.ImpactLaw.apply, here in C++ for the simulator's event path):
//   Jn = nᵀ J(q) (tip frame, LOCAL_WORLD_ALIGNED, linear rows), M = CRBA(q),
//   y = M⁻¹ Jnᵀ (Cholesky), λ = −(1 + e) Jn q̇⁻ / (Jn y) if Jn q̇⁻ < 0 else 0,
//   q̇⁺ = q̇⁻ + λ y.
// The normal is the plane's (set_tip), else the 3 numbers at normal_address (the surface's
// normal at the tip, evaluated by the caller), and then the contact check is the caller's.
// out receives [q̇⁺ (n), λ, KE⁻, KE⁺, Jn q̇⁻, Jn q̇⁺, (Jn y)⁻¹, f, |Jn|, |J|_F].
// Status: 0 done; 1 the tip is off the plane (|f| > contact_tol); 2 singular contact
// (|Jn| <= singular_tol |J|_F); 3 M not positive definite. On a non-zero status the caller
// runs the numpy ImpactLaw, which raises the typed error with its message.
PyObject* impact(PyObject*, PyObject* const* args, Py_ssize_t nargs) {
  Stepper* s = tip_stepper(args, nargs, 7, "impact");
  if (s == nullptr) return nullptr;
  auto* x = static_cast<const double*>(PyLong_AsVoidPtr(args[1]));
  auto* normal = static_cast<const double*>(PyLong_AsVoidPtr(args[2]));
  const double e = PyFloat_AsDouble(args[3]);
  const double tol = PyFloat_AsDouble(args[4]);
  const double singular_tol = PyFloat_AsDouble(args[5]);
  auto* out = static_cast<double*>(PyLong_AsVoidPtr(args[6]));
  if (PyErr_Occurred()) return nullptr;
  if (!s->plane && normal == nullptr) {
    PyErr_SetString(PyExc_ValueError, "impact needs the normal for a surface other than a plane");
    return nullptr;
  }
  const int n = s->n;
  Workspace& ws = *s->work[0];
  CMap q(x, n), v(x + n, n);
  const auto fid = static_cast<pinocchio::FrameIndex>(s->frame);
  ws.jac.setZero();
  pinocchio::computeFrameJacobian(s->model, ws.data, q, fid, pinocchio::LOCAL_WORLD_ALIGNED,
                                  ws.jac);
  // computeFrameJacobian ran the forward kinematics of q: the tip placement is current
  const auto& p = pinocchio::updateFramePlacement(s->model, ws.data, fid).translation();
  Eigen::Vector3d nrm;
  double f = 0.0;
  if (s->plane) {
    nrm << s->pn[0], s->pn[1], s->pn[2];
    f = nrm.dot(p) + s->pn[3];
  } else {
    nrm << normal[0], normal[1], normal[2];
  }
  const Eigen::VectorXd jn = ws.jac.topRows<3>().transpose() * nrm;
  const double jn_norm = jn.norm();
  const double j_norm = ws.jac.topRows<3>().norm();
  Eigen::MatrixXd mass = pinocchio::crba(s->model, ws.data, q, pinocchio::Convention::WORLD);
  mass.triangularView<Eigen::StrictlyLower>() = mass.transpose();  // CRBA fills the upper part
  double* tail = out + n;
  tail[5] = 0.0;
  tail[6] = f;
  tail[7] = jn_norm;
  tail[8] = j_norm;
  if (s->plane && !(std::fabs(f) <= tol)) return PyLong_FromLong(1);
  if (!(jn_norm > singular_tol * j_norm)) return PyLong_FromLong(2);
  const Eigen::LLT<Eigen::MatrixXd> llt(mass);
  if (llt.info() != Eigen::Success) return PyLong_FromLong(3);
  const Eigen::VectorXd y = llt.solve(jn);
  const double jmj = jn.dot(y);
  if (!(jmj > 0.0)) return PyLong_FromLong(3);
  const double vn_pre = jn.dot(v);
  const double m_eff = 1.0 / jmj;
  const double lambda = vn_pre < 0.0 ? -(1.0 + e) * m_eff * vn_pre : 0.0;
  Map v_post(out, n);
  v_post = v + lambda * y;
  tail[0] = lambda;
  tail[1] = 0.5 * v.dot(mass * v);
  tail[2] = 0.5 * v_post.dot(mass * v_post);
  tail[3] = vn_pre;
  tail[4] = jn.dot(v_post);
  tail[5] = m_eff;
  return PyLong_FromLong(0);
}

// touch(address, nbytes, threads) -> None
// Writes a zero byte into every 4096-byte page of [address, address + nbytes) (and its
// last byte), shared among ``threads`` OpenMP threads, GIL released: the first-touch
// page faults of a freshly allocated log, taken in parallel before the rows are written.
// The caller guarantees the range holds nothing yet (its bytes are overwritten).
PyObject* touch(PyObject*, PyObject* const* args, Py_ssize_t nargs) {
  if (nargs != 3) {
    PyErr_SetString(PyExc_TypeError, "touch expects 3 arguments");
    return nullptr;
  }
  auto* p = static_cast<volatile char*>(PyLong_AsVoidPtr(args[0]));
  const Py_ssize_t nbytes = PyLong_AsSsize_t(args[1]);
  const long threads = PyLong_AsLong(args[2]);
  if (PyErr_Occurred()) return nullptr;
  if (nbytes <= 0) Py_RETURN_NONE;
  if (p == nullptr || threads < 1) {
    PyErr_SetString(PyExc_ValueError, "touch needs an address and threads >= 1");
    return nullptr;
  }
  const Py_ssize_t page = 4096;
  const Py_ssize_t count = (nbytes + page - 1) / page;
  Py_BEGIN_ALLOW_THREADS
  if (threads == 1) {
    for (Py_ssize_t i = 0; i < count; ++i) p[i * page] = 0;
  } else {
#pragma omp parallel for num_threads(static_cast<int>(threads)) schedule(dynamic, 64)
    for (Py_ssize_t i = 0; i < count; ++i) p[i * page] = 0;
  }
  p[nbytes - 1] = 0;
  Py_END_ALLOW_THREADS
  Py_RETURN_NONE;
}

PyMethodDef kMethods[] = {
    {"create", create, METH_VARARGS, "create(serialized_model: bytes) -> stepper"},
    {"set_damping", set_damping, METH_VARARGS, "set_damping(stepper, damping) -> None"},
    {"step", reinterpret_cast<PyCFunction>(reinterpret_cast<void (*)(void)>(step)),
     METH_FASTCALL, "step(stepper, x0, tau, h, x1, a1) -> None (buffer addresses)"},
    {"set_tip", set_tip, METH_VARARGS, "set_tip(stepper, frame, plane | None) -> None"},
    {"gap", reinterpret_cast<PyCFunction>(reinterpret_cast<void (*)(void)>(gap)),
     METH_FASTCALL, "gap(stepper, x, out) -> (f, fdot) | None (tip pos/vel in out)"},
    {"step_gap", reinterpret_cast<PyCFunction>(reinterpret_cast<void (*)(void)>(step_gap)),
     METH_FASTCALL, "step_gap(stepper, x0, tau, h, x1, a1, out) -> (f, fdot, max |v|)"},
    {"batch_step_gap",
     reinterpret_cast<PyCFunction>(reinterpret_cast<void (*)(void)>(batch_step_gap)),
     METH_FASTCALL,
     "batch_step_gap(stepper, threads, B, q0, v0, tau, h, q1, v1, f0, fd0, f1, fd1, tip, "
     "h1max, margin, need) -> (max |v|, needed)"},
    {"impact", reinterpret_cast<PyCFunction>(reinterpret_cast<void (*)(void)>(impact)),
     METH_FASTCALL,
     "impact(stepper, x, normal | 0, e, contact_tol, singular_tol, out) -> status"},
    {"touch", reinterpret_cast<PyCFunction>(reinterpret_cast<void (*)(void)>(touch)),
     METH_FASTCALL, "touch(address, nbytes, threads) -> None (first-touch page faults)"},
    {nullptr, nullptr, 0, nullptr}};

PyModuleDef kModule = {PyModuleDef_HEAD_INIT, "_native", "Native RK4 step (Pinocchio ABA).",
                       -1, kMethods};

}  // namespace

PyMODINIT_FUNC PyInit__native(void) { return PyModule_Create(&kModule); }
