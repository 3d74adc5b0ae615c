// Native RK4 step of one robot for impactpb's B = 1 hot path.
//
// One call integrates one RK4 step of q̈ = ABA(q, q̇, τ − D q̇) (eq. (3)) with Pinocchio's
// C++ ABA (WORLD convention, the variant pin.aba and pin.abaInParallel run), so that the
// four ABA calls of a step cost one Python call instead of four plus ~20 numpy operations.
// The arithmetic is element for element that of impactpb.sim.integrate.SingleRK4 (compiled
// with -ffp-contract=off, no FMA), so both back ends give bitwise identical trajectories.
//
// The model arrives as Pinocchio's own serialisation (pin.Model.saveToString()), so this
// module never touches a boost.python object.
#define PY_SSIZE_T_CLEAN
#include <Python.h>

#include <pinocchio/algorithm/aba.hpp>
#include <pinocchio/algorithm/frames.hpp>
#include <pinocchio/algorithm/kinematics.hpp>
#include <pinocchio/multibody.hpp>
#include <pinocchio/serialization.hpp>

#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

namespace {

using Vec = Eigen::VectorXd;
using Map = Eigen::Map<Vec>;
using CMap = Eigen::Map<const Vec>;

struct Stepper {
  pinocchio::Model model;
  pinocchio::Data data;
  int n = 0;
  bool damped = false;
  long frame = -1;       // tip frame of gap(); -1: not set
  bool plane = false;    // gap() also evaluates the plane n . x + c
  double pn[4] = {0.0, 0.0, 0.0, 0.0};
  Vec damping, tau_eff, x2, x3, x4, k1, k2, k3, k4, w;

  explicit Stepper(const std::string& serialized) {
    model.loadFromString(serialized);
    data = pinocchio::Data(model);
    n = model.nv;
    damping = Vec::Zero(n);
    tau_eff = Vec::Zero(n);
    for (Vec* v : {&x2, &x3, &x4, &k1, &k2, &k3, &k4, &w}) *v = Vec::Zero(2 * n);
  }

  // q̈ at (x = [q | q̇]) into the second half of k; the first half of k receives q̇.
  void accel(const double* x, const double* tau, Vec& k) {
    CMap q(x, n), v(x + n, n);
    CMap t(tau, n);
    if (damped) {
      for (int i = 0; i < n; ++i) tau_eff[i] = t[i] - damping[i] * v[i];
      pinocchio::aba(model, data, q, v, tau_eff, pinocchio::Convention::WORLD);
    } else {
      pinocchio::aba(model, data, q, v, t, pinocchio::Convention::WORLD);
    }
    for (int i = 0; i < n; ++i) {
      k[i] = v[i];
      k[n + i] = data.ddq[i];
    }
  }

  // Same operation order as SingleRK4.step: s.x = (k * c) + x0 ; w = ((k2 + k3) * 2 ...).
  void step(const double* x0, const double* tau, double h, double* x1, double* a1_out) {
    const int m = 2 * n;
    const double half = 0.5 * h;
    accel(x0, tau, k1);
    for (int i = 0; i < m; ++i) x2[i] = k1[i] * half + x0[i];
    accel(x2.data(), tau, k2);
    for (int i = 0; i < m; ++i) x3[i] = k2[i] * half + x0[i];
    accel(x3.data(), tau, k3);
    for (int i = 0; i < m; ++i) x4[i] = k3[i] * h + x0[i];
    accel(x4.data(), tau, k4);
    const double sixth = h / 6.0;
    for (int i = 0; i < m; ++i) {
      double s = k2[i] + k3[i];
      s = s + s;
      s = s + k1[i];
      s = s + k4[i];
      s = s * sixth;
      x1[i] = x0[i] + s;
    }
    if (a1_out != nullptr)
      for (int i = 0; i < n; ++i) a1_out[i] = k1[n + i];
  }

  // Tip position and LOCAL_WORLD_ALIGNED linear velocity at x = [q | q̇] into out[0:6]:
  // the calls of impactpb.sim.kinematics.TipGap (forwardKinematics, updateFramePlacement,
  // getFrameVelocity), so the numbers are the same. With a plane, (f, ḟ) in the operation
  // order of TipGap's float arithmetic: n0 x0 + n1 x1 + n2 x2 + c and n0 y0 + n1 y1 + n2 y2.
  void gap(const double* x, double* out, double& f, double& fd) {
    CMap q(x, n), v(x + n, n);
    const auto fid = static_cast<pinocchio::FrameIndex>(frame);
    pinocchio::forwardKinematics(model, data, q, v);
    const auto& p = pinocchio::updateFramePlacement(model, data, fid).translation();
    const pinocchio::Motion vel =
        pinocchio::getFrameVelocity(model, data, fid, pinocchio::LOCAL_WORLD_ALIGNED);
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
  s->step(x0, tau, h, x1, a1);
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
  s->gap(x, out, f, fd);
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
  s->step(x0, tau, h, x1, a1);
  double f = std::nan(""), fd = std::nan("");
  s->gap(x1, out, f, fd);
  // largest |q̇_i| of the end state, NaN if any q̇_i is NaN (the divergence test)
  double vmax = 0.0;
  for (int i = 0; i < s->n; ++i) {
    const double a = std::fabs(x1[s->n + i]);
    if (!(a <= vmax)) vmax = a;  // a NaN sticks: NaN <= x is false
    if (std::isnan(vmax)) break;
  }
  return Py_BuildValue("(ddd)", f, fd, vmax);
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
    {nullptr, nullptr, 0, nullptr}};

PyModuleDef kModule = {PyModuleDef_HEAD_INIT, "_native", "Native RK4 step (Pinocchio ABA).",
                       -1, kMethods};

}  // namespace

PyMODINIT_FUNC PyInit__native(void) { return PyModule_Create(&kModule); }
