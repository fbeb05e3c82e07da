/// @file controller_section.cpp
/// Reads a controller section through the controller's own parameter declaration (params.hpp,
/// control/registry.hpp): this file knows no controller type.

#include <memory>
#include <stdexcept>

#include "pamctl/control/registry.hpp"
#include "pamctl/error.hpp"
#include "pamctl/fuzzy/membership.hpp"
#include "sections.hpp"

namespace pamctl::io {

Eigen::VectorXd to_eigen(const std::vector<double>& v) {
  return Eigen::Map<const Eigen::VectorXd>(v.data(), static_cast<Eigen::Index>(v.size()));
}
std::vector<double> to_std(const Eigen::VectorXd& v) { return {v.data(), v.data() + v.size()}; }

namespace {

Eigen::MatrixXd to_eigen(const std::vector<std::vector<double>>& m) {
  Eigen::MatrixXd out(static_cast<Eigen::Index>(m.size()), static_cast<Eigen::Index>(m.empty() ? 0 : m[0].size()));
  for (std::size_t i = 0; i < m.size(); ++i)
    for (std::size_t j = 0; j < m[i].size(); ++j) out(idx(i), idx(j)) = m[i][j];
  return out;
}
std::vector<std::vector<double>> to_std(const Eigen::MatrixXd& m) {
  std::vector<std::vector<double>> out(static_cast<std::size_t>(m.rows()));
  for (Eigen::Index i = 0; i < m.rows(); ++i)
    for (Eigen::Index j = 0; j < m.cols(); ++j) out[static_cast<std::size_t>(i)].push_back(m(i, j));
  return out;
}

const std::vector<std::string> kMfPresets{"paper-eq46", "paper-eq46-5"};

fuzzy::InputPartition read_partition(ConfigSection& sec, const std::string& key, const std::string& def) {
  if (!sec.is_list(key)) {
    const std::string name = sec.choice(key, def, kMfPresets);
    return name == "paper-eq46" ? fuzzy::paper_eq46_partition() : fuzzy::paper_eq46_partition5();
  }
  std::vector<fuzzy::MembershipFunction> mfs;
  for (auto& item : sec.section_list(key)) {
    fuzzy::MembershipFunction mf;
    mf.name = item.text("name", "MF" + std::to_string(mfs.size() + 1));
    const std::string shape =
        item.choice("shape", "gaussian", {"gaussian", "triangular", "sigmoid-left", "sigmoid-right"});
    const std::size_t np = shape == "triangular" ? 3 : 2;
    const auto p = item.list("params", {}, np);
    mf.shape = shape == "gaussian"       ? fuzzy::MfShape::Gaussian
               : shape == "triangular"   ? fuzzy::MfShape::Triangular
               : shape == "sigmoid-left" ? fuzzy::MfShape::SigmoidLeft
                                         : fuzzy::MfShape::SigmoidRight;
    for (std::size_t i = 0; i < np; ++i) mf.p[i] = p[i];
    try {
      mf.validate();
    } catch (const std::invalid_argument& e) {
      item.fail("params", e.what());
    }
    item.finish();
    mfs.push_back(mf);
  }
  return fuzzy::InputPartition(std::move(mfs));
}

/// The YAML side of a parameter declaration: every visit reads its key from the current
/// section (range-checked, recorded in the effective config), in declaration order.
class SectionReader final : public ParamVisitor {
 public:
  SectionReader(ConfigSection& top, std::size_t n) : top_(top), n_(n) {}
  void number(const Param& p, double& v) override { v = cur().number(key(p), v, p.range); }
  void integer(const Param& p, int& v, int lo, int hi) override {
    v = static_cast<int>(cur().integer(key(p), v, lo, hi));
  }
  void boolean(const Param& p, bool& v) override { v = cur().boolean(key(p), v); }
  void choice(const Param& p, std::string& v, const std::vector<std::string>& allowed) override {
    v = cur().choice(key(p), v, allowed);
  }
  using ParamVisitor::choice;
  void joint_vector(const Param& p, Eigen::VectorXd& v) override {
    v = io::to_eigen(cur().vector(key(p), io::to_std(v), n_, p.range));
  }
  void joint_matrix(const Param& p, Eigen::MatrixXd& m) override {
    const auto rows = cur().matrix(key(p), to_std(m), n_, p.range);
    for (const auto& row : rows)
      if (row.size() != n_)
        cur().fail(key(p), "expected " + std::to_string(n_) + " rows of " + std::to_string(n_) + " numbers");
    m = to_eigen(rows);
  }
  void membership_functions(const Param& p, fuzzy::InputPartition& v, std::string_view preset) override {
    v = read_partition(cur(), key(p), std::string(preset));
  }
  void begin_section(std::string_view k, std::string_view) override {
    nested_.push_back(std::make_unique<ConfigSection>(cur().section(std::string(k))));
  }
  void end_section() override {
    nested_.back()->finish();
    nested_.pop_back();
  }
  [[nodiscard]] std::size_t joints() const noexcept override { return n_; }
  [[nodiscard]] bool given(std::string_view k) const override {
    return (nested_.empty() ? top_ : *nested_.back()).has(std::string(k));
  }
  void fail(std::string_view k, const std::string& what) override { cur().fail(std::string(k), what); }

  /// Fails at a key path below the top section ("projection.sigma_max").
  [[noreturn]] void fail_at(const std::string& path, const std::string& what) {
    const std::size_t dot = path.rfind('.');
    if (dot == std::string::npos) top_.fail(path, what);
    ConfigSection s = top_.section(path.substr(0, dot));
    s.fail(path.substr(dot + 1), what);
  }

 private:
  static std::string key(const Param& p) { return std::string(p.key); }
  ConfigSection& cur() { return nested_.empty() ? top_ : *nested_.back(); }
  ConfigSection& top_;
  std::size_t n_;
  std::vector<std::unique_ptr<ConfigSection>> nested_;
};

void read_drive(ConfigSection& sec, ControllerConfig& c, std::size_t n, bool rig) {
  if (!rig) {  // refuse every drive key: `drive` and those PamDriveConfig declares
    std::vector<std::string> keys{"drive"};
    PamDriveConfig declared;
    ParamTable t;
    visit_params(t, declared);
    for (const auto& row : t.rows()) keys.push_back(row.key);
    for (const auto& k : keys)
      if (sec.has(k)) sec.fail(k, "valve drive settings need plant type pam-rig");
    return;
  }
  c.drive = sec.choice("drive", c.drive, {"auto", "volts", "inverse", "observer"});
  SectionReader r(sec, n);
  visit_params(r, c.drive_config);
}

}  // namespace

void read_controller(ConfigSection sec, ControllerConfig& c, std::size_t n,
                     const std::map<std::string, ControllerConfig>& defaults, const std::string& plant,
                     const std::filesystem::path& base, const std::string& forced) {
  c.type = forced.empty() ? sec.choice("type", c.type, controller_types()) : forced;
  if (!forced.empty() && sec.has("type") && sec.choice("type", forced, controller_types()) != forced)
    sec.fail("type", "must be " + forced + " inside controllers." + forced);
  const ControllerType& row = controller_type(c.type);
  if (row.needs_two_link_model && plant == "serial") {
    std::vector<std::string> ok;
    for (const auto& r : controller_registry())
      if (!r.needs_two_link_model) ok.push_back(r.name);
    std::string list;
    for (std::size_t i = 0; i < ok.size(); ++i) list += (i == 0 ? "" : i + 1 == ok.size() ? " or " : ", ") + ok[i];
    sec.fail("type", c.type +
                         " needs an estimated model and supports plant type two-link only (for serial plants use " +
                         list + ")");
  }
  c = defaults.at(c.type);
  read_drive(sec, c, n, plant == "pam-rig");
  SectionReader r(sec, n);
  row.visit(r, c.params);
  const auto check = [&] {
    try {
      (void)row.make(c.params);  // cross-key constraints the constructor checks (B0 inside the projection set, ...)
    } catch (const ParamError& e) {
      r.fail_at(e.key(), e.what());
    } catch (const std::invalid_argument& e) {
      sec.fail("type", e.what());
    }
  };
  check();
  if (sec.has("warm_start")) {  // after the parameters: the files must fit their rule grid
    if (row.warm_start == nullptr) {
      std::string with;
      for (const auto& t : controller_registry())
        if (t.warm_start) with += (with.empty() ? "" : ", ") + t.name;
      sec.fail("warm_start",
               "controller type " + c.type + " has no adaptive fuzzy systems to start from files (" + with + " has)");
    }
    const std::filesystem::path given = sec.text("warm_start", "");
    try {
      row.warm_start(c.params, given.is_absolute() ? given : base / given);
    } catch (const InputError& e) {
      sec.fail("warm_start", e.what());
    }
    check();  // the warm state against the settings (B̂ inside the projection set, ...)
  }
  sec.finish();
}

}  // namespace pamctl::io
