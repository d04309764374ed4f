// The model objects: AeroTable (measured Cd, Cl, Cm as the mirrored natural spline), Javelin
// (Table 1 mass properties), air state, and the argument converters shared by every binding.
#include <cmath>
#include <sstream>

#include "common.hpp"
#include "turbojav/atmosphere.hpp"
#include "turbojav/effects.hpp"

namespace turbojav::py_bindings {

bool as_path(const py::handle& obj, std::string& out) {
  if (py::isinstance<py::str>(obj)) {
    out = obj.cast<std::string>();
    return true;
  }
  if (py::hasattr(obj, "__fspath__")) {
    out = py::str(obj.attr("__fspath__")()).cast<std::string>();
    return true;
  }
  return false;
}

AeroTable aero_from_arg(const py::object& aero) {
  if (aero.is_none()) return default_aero_table();
  if (py::isinstance<AeroTable>(aero)) return aero.cast<AeroTable>();
  std::string path;
  if (as_path(aero, path)) return read_aero_csv(path);
  throw InvalidInput("aero = " + py::repr(aero).cast<std::string>() +
                     ", need None, an AeroTable or a path to an aero CSV");
}

JavelinModel javelin_from_arg(const py::object& javelin) {
  if (javelin.is_none()) return default_javelin();
  if (py::isinstance<JavelinModel>(javelin)) return javelin.cast<JavelinModel>();
  std::string path;
  if (as_path(javelin, path)) return read_javelin_json(path);
  throw InvalidInput("javelin = " + py::repr(javelin).cast<std::string>() +
                     ", need None, a Javelin or a path to a javelin JSON file");
}

FlightModel make_model(double k, const py::object& aero, const py::object& javelin,
                       const py::object& effects) {
  detail::require(std::isfinite(k) && k >= 0.0, "k", k, "k >= 0 (0 = simulation A)");
  FlightModel m;
  m.javelin = javelin_from_arg(javelin);
  m.javelin.validate();
  m.aero = aero_from_arg(aero);
  if (k != 0.0) m.effects.push_back(make_effect(PitchDampingQuadratic::kName, {k}));
  if (!effects.is_none()) {
    if (!py::isinstance<py::dict>(effects))
      throw InvalidInput("effects = " + py::repr(effects).cast<std::string>() +
                         ", need a dict {name: [params]} (names: turbojav_core.effect_names())");
    for (auto item : effects.cast<py::dict>()) {
      const std::string name = py::str(item.first).cast<std::string>();
      if (name == PitchDampingQuadratic::kName && k != 0.0)
        throw InvalidInput("effects['" + name + "'] given together with k = " + std::to_string(k) +
                           ", need k = 0 when the term is in effects");
      std::vector<double> params;
      if (py::isinstance<py::float_>(item.second) || py::isinstance<py::int_>(item.second))
        params.push_back(item.second.cast<double>());
      else
        params = item.second.cast<std::vector<double>>();
      m.effects.push_back(make_effect(name, params));
    }
  }
  return m;
}

Environment make_env(double temperature_C, double pressure_Pa) {
  Environment e;
  e.air = make_air(temperature_C, pressure_Pa);
  return e;
}

Method parse_method(const std::string& s) { return method_from_name(s); }

GroundContact parse_ground(const std::string& s) {
  if (s == "com") return GroundContact::kCentreOfMass;
  if (s == "tip") return GroundContact::kTip;
  throw InvalidInput("ground = '" + s + "', need 'com' or 'tip'");
}

py::array_t<double> to_array(const std::vector<double>& v) {
  py::array_t<double> a(static_cast<py::ssize_t>(v.size()));
  std::copy(v.begin(), v.end(), a.mutable_data());
  return a;
}

py::object to_dataframe(const py::dict& columns, const std::string& owner,
                        const std::string& numpy_alternative) {
  py::module_ pd;
  try {
    pd = py::module_::import("pandas");
  } catch (const py::error_already_set&) {
    throw py::import_error(owner + " needs pandas (optional: pip install pandas); " +
                           numpy_alternative + " gives the same columns as numpy arrays");
  }
  return pd.attr("DataFrame")(columns);
}

namespace {

std::vector<double> opt_vec(const py::object& o) {
  return o.is_none() ? std::vector<double>{} : o.cast<std::vector<double>>();
}

AeroTable table_from_arrays(const std::vector<double>& alpha_deg, const std::vector<double>& cd,
                            const std::vector<double>& cl, const std::vector<double>& cm,
                            const py::object& dcd, const py::object& dcl, const py::object& dcm,
                            double re_ref) {
  AeroTableData d;
  d.alpha_deg = alpha_deg;
  d.cd = cd;
  d.cl = cl;
  d.cm = cm;
  d.dcd_dlnre = opt_vec(dcd);
  d.dcl_dlnre = opt_vec(dcl);
  d.dcm_dlnre = opt_vec(dcm);
  d.re_ref = re_ref;
  return AeroTable(std::move(d));
}

using CArray = py::array_t<double, py::array::c_style | py::array::forcecast>;

py::tuple evaluate(const AeroTable& t, CArray alpha_deg, CArray re) {
  if (t.data().alpha_deg.empty()) throw InvalidInput("AeroTable is empty, need a table with rows");
  py::buffer_info ab = alpha_deg.request();
  py::buffer_info rb = re.request();
  const bool re_scalar = rb.size == 1;
  if (!re_scalar && rb.size != ab.size)
    throw InvalidInput("AeroTable.evaluate: re has " + std::to_string(rb.size) +
                       " values, need 1 or as many as alpha_deg (" + std::to_string(ab.size) + ")");
  std::vector<py::ssize_t> shape(ab.shape.begin(), ab.shape.end());
  py::array_t<double> cd(shape), cl(shape), cm(shape);
  const double* av = alpha_deg.data();
  const double* rv = re.data();
  double* pd = cd.mutable_data();
  double* pl = cl.mutable_data();
  double* pm = cm.mutable_data();
  for (py::ssize_t i = 0; i < ab.size; ++i) {
    const double al = av[i], rei = rv[re_scalar ? 0 : i];
    detail::require(std::isfinite(al), "alpha_deg[" + std::to_string(i) + "]", al,
                    "a finite number");
    detail::require(std::isfinite(rei) && rei >= 0.0, "re[" + std::to_string(i) + "]", rei,
                    ">= 0 (0 = ignore Reynolds slopes)");
    const AeroCoefficients c = t.eval(deg_to_rad(al), rei);
    pd[i] = c.cd;
    pl[i] = c.cl;
    pm[i] = c.cm;
  }
  return py::make_tuple(cd, cl, cm);
}

void bind_aero_table(py::module_& m) {
  py::class_<AeroTable>(
      m, "AeroTable",
      "Measured Cd, Cl, Cm(alpha [, Re]) as a mirrored natural cubic spline.\n\n"
      "Rows are alpha >= 0 [deg]; Cd is mirrored even, Cl and Cm odd. Beyond the\n"
      "last measured alpha the cross-flow continuation of aero_table.hpp applies.\n"
      "Optional Reynolds slopes: c(a, Re) = c(a) + dc/dlnRe(a) ln(Re / re_ref).")
      .def(py::init(&table_from_arrays), py::arg("alpha_deg"), py::arg("cd"), py::arg("cl"),
           py::arg("cm"), py::arg("dcd_dlnre") = py::none(), py::arg("dcl_dlnre") = py::none(),
           py::arg("dcm_dlnre") = py::none(), py::arg("re_ref") = 0.0,
           "Build from arrays: alpha_deg [deg] (>= 0, strictly increasing, last < 89), the\n"
           "dimensionless coefficients cd, cl, cm of the same length, optional Reynolds slopes\n"
           "(all three or none) and their reference Reynolds number re_ref [-].\n"
           "Raises ValueError naming the offending field.")
      .def_static("from_arrays", &table_from_arrays, py::arg("alpha_deg"), py::arg("cd"),
                  py::arg("cl"), py::arg("cm"), py::arg("dcd_dlnre") = py::none(),
                  py::arg("dcl_dlnre") = py::none(), py::arg("dcm_dlnre") = py::none(),
                  py::arg("re_ref") = 0.0, "Same as AeroTable(alpha_deg [deg], cd, cl, cm, ...).")
      .def_static(
          "from_csv", [](const py::object& path) { return aero_from_arg(path); }, py::arg("path"),
          "Read an aero CSV alpha_deg,Cd,Cl,Cm[,dCd_dlnRe,dCl_dlnRe,dCm_dlnRe,Re_ref] (angles in\n"
          "degrees, coefficients dimensionless). Raises DataError naming file and line.")
      .def_static("default", &default_aero_table,
                  "The project's default table: <data dir>/aero_coefficients.csv, the same table\n"
                  "the CLI uses without --aero.")
      .def("evaluate", &evaluate, py::arg("alpha_deg"), py::arg("re") = 0.0,
           "Coefficients at angles of attack alpha_deg [deg] (scalar or array, any value:\n"
           "wrapped to (-180, 180]) and Reynolds number re [-] (0: ignore the slopes).\n"
           "Returns (cd, cl, cm): float64 arrays of the shape of alpha_deg, dimensionless.")
      .def("__call__", &evaluate, py::arg("alpha_deg"), py::arg("re") = 0.0,
           "Same as evaluate(alpha_deg [deg], re [-]) -> (cd, cl, cm).")
      .def(
          "beyond_range",
          [](const AeroTable& t, double a) { return t.beyond_range(deg_to_rad(a)); },
          py::arg("alpha_deg"), "True if |alpha_deg| [deg] lies beyond the measured range.")
      .def_property_readonly(
          "alpha_deg", [](const AeroTable& t) { return to_array(t.data().alpha_deg); },
          "Table rows' angle of attack [deg] (copy).")
      .def_property_readonly(
          "cd", [](const AeroTable& t) { return to_array(t.data().cd); },
          "Table rows' drag coefficient Cd [-] (copy).")
      .def_property_readonly(
          "cl", [](const AeroTable& t) { return to_array(t.data().cl); },
          "Table rows' lift coefficient Cl [-] (copy).")
      .def_property_readonly(
          "cm", [](const AeroTable& t) { return to_array(t.data().cm); },
          "Table rows' pitching-moment coefficient Cm about the CoM [-] (copy).")
      .def_property_readonly(
          "dcd_dlnre", [](const AeroTable& t) { return to_array(t.data().dcd_dlnre); },
          "Reynolds slopes dCd/dln(Re) [-] (empty without slopes).")
      .def_property_readonly(
          "dcl_dlnre", [](const AeroTable& t) { return to_array(t.data().dcl_dlnre); },
          "Reynolds slopes dCl/dln(Re) [-] (empty without slopes).")
      .def_property_readonly(
          "dcm_dlnre", [](const AeroTable& t) { return to_array(t.data().dcm_dlnre); },
          "Reynolds slopes dCm/dln(Re) [-] (empty without slopes).")
      .def_property_readonly(
          "re_ref", [](const AeroTable& t) { return t.data().re_ref; },
          "Reference Reynolds number of the slopes [-] (0 without slopes).")
      .def_property_readonly("has_reynolds", &AeroTable::has_reynolds,
                             "True if the table carries Reynolds slopes.")
      .def_property_readonly(
          "alpha_edge_deg", [](const AeroTable& t) { return rad_to_deg(t.alpha_edge_rad()); },
          "Largest measured |alpha| [deg].")
      .def_property_readonly(
          "cl0_offset", &AeroTable::cl0_offset,
          "Measured Cl at alpha = 0 (a balance offset, not used by the spline) [-].")
      .def_property_readonly(
          "cm0_offset", &AeroTable::cm0_offset,
          "Measured Cm at alpha = 0 (a balance offset, not used by the spline) [-].")
      .def("__repr__", [](const AeroTable& t) {
        std::ostringstream os;
        os << "AeroTable(" << t.data().alpha_deg.size() << " rows, alpha 0.."
           << rad_to_deg(t.alpha_edge_rad()) << " deg"
           << (t.has_reynolds() ? ", with Re slopes" : "") << ")";
        return os.str();
      });
}

void bind_javelin(py::module_& m) {
  py::class_<JavelinModel>(m, "Javelin", "Mass and geometry of a turbo-jav (Table 1 defaults), SI.")
      .def(py::init([](double length_m, double mass_kg, double diameter_m, double area_m2,
                       double com_from_tip_m, double inertia_kgm2) {
             JavelinModel j;
             j.length_m = length_m;
             j.mass_kg = mass_kg;
             j.diameter_m = diameter_m;
             j.area_m2 = area_m2;
             j.com_from_tip_m = com_from_tip_m;
             j.inertia_kgm2 = inertia_kgm2;
             j.validate();
             return j;
           }),
           py::arg("length_m") = 0.696, py::arg("mass_kg") = 0.307, py::arg("diameter_m") = 0.0372,
           py::arg("area_m2") = 1.09e-3, py::arg("com_from_tip_m") = 0.376,
           py::arg("inertia_kgm2") = 1.34e-2,
           "Javelin from length_m [m], mass_kg [kg], diameter_m [m], area_m2 (reference\n"
           "cross-section S) [m^2], com_from_tip_m [m], inertia_kgm2 (pitch, about the CoM)\n"
           "[kg m^2]. Raises ValueError naming a non-physical field.")
      .def_static(
          "from_json", [](const py::object& path) { return javelin_from_arg(path); },
          py::arg("path"),
          "Read a javelin JSON {length_m, mass_kg, diameter_m, area_m2, com_from_tip_m,\n"
          "inertia_kgm2}; missing keys keep Table 1. Raises DataError naming the file.")
      .def_static("default", &default_javelin,
                  "The default javelin: <data dir>/javelin.json, else Table 1 (as the CLI).")
      .def_readonly("length_m", &JavelinModel::length_m, "Overall length l [m].")
      .def_readonly("mass_kg", &JavelinModel::mass_kg, "Mass m [kg].")
      .def_readonly("diameter_m", &JavelinModel::diameter_m, "Body diameter d [m].")
      .def_readonly("area_m2", &JavelinModel::area_m2, "Reference cross-section S [m^2].")
      .def_readonly("com_from_tip_m", &JavelinModel::com_from_tip_m, "CoM from the tip [m].")
      .def_readonly("inertia_kgm2", &JavelinModel::inertia_kgm2,
                    "Pitch inertia about the CoM [kg m^2].")
      .def("__repr__", [](const JavelinModel& j) {
        std::ostringstream os;
        os << "Javelin(length_m=" << j.length_m << ", mass_kg=" << j.mass_kg
           << ", diameter_m=" << j.diameter_m << ", area_m2=" << j.area_m2
           << ", com_from_tip_m=" << j.com_from_tip_m << ", inertia_kgm2=" << j.inertia_kgm2 << ")";
        return os.str();
      });
}

}  // namespace

void bind_model(py::module_& m) {
  bind_aero_table(m);
  bind_javelin(m);
  py::class_<Air> air(m, "Air", "Air state (atmosphere.hpp); readable as the dict air() returned.");
  air.def_readonly("temperature_C", &Air::temperature_C, "air temperature [C]")
      .def_readonly("pressure_Pa", &Air::pressure_Pa, "static pressure [Pa]")
      .def_readonly("rho_kgm3", &Air::rho_kgm3, "density [kg/m^3] (ideal gas)")
      .def_readonly("mu_Pas", &Air::mu_Pas, "dynamic viscosity [Pa s] (Sutherland)")
      .def("__repr__", [](const Air& a) {
        return "Air(temperature_C=" + py::repr(py::float_(a.temperature_C)).cast<std::string>() +
               ", pressure_Pa=" + py::repr(py::float_(a.pressure_Pa)).cast<std::string>() +
               ", rho_kgm3=" + py::repr(py::float_(a.rho_kgm3)).cast<std::string>() + ")";
      });
  def_dict_view(
      air,
      [](const Air& a) {
        py::dict d;
        d["temperature_C"] = a.temperature_C;
        d["pressure_Pa"] = a.pressure_Pa;
        d["rho_kgm3"] = a.rho_kgm3;
        d["mu_Pas"] = a.mu_Pas;
        return d;
      },
      "{temperature_C, pressure_Pa, rho_kgm3, mu_Pas}: the fields as a dict.");
  m.def("air", &make_air, py::arg("temperature_C") = 20.0, py::arg("pressure_Pa") = 101325.0,
        "Air state from temperature_C [C] and pressure_Pa [Pa]: an Air with rho_kgm3 [kg/m^3]\n"
        "(ideal gas) and mu_Pas [Pa s] (Sutherland); a['rho_kgm3'] and to_dict() also work.");
  m.def(
      "reynolds",
      [](double speed_mps, double temperature_C, double pressure_Pa, double length_m) {
        return reynolds(make_air(temperature_C, pressure_Pa), speed_mps, length_m);
      },
      py::arg("speed_mps"), py::arg("temperature_C") = 20.0, py::arg("pressure_Pa") = 101325.0,
      py::arg("length_m") = 0.696,
      "Reynolds number rho V l / mu [-] at speed_mps [m/s], air temperature_C [C],\n"
      "pressure_Pa [Pa], reference length_m [m] (the javelin length).");
  m.def("effect_names", &effect_names,
        "Names of the extra model terms accepted by effects= {name: [params]}.");
  m.def("default_data_dir", &default_data_dir,
        "The bundled data folder: the same as data_dir() (kept for existing callers).");
}

}  // namespace turbojav::py_bindings
