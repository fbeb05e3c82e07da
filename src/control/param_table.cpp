#include "pamctl/control/param_table.hpp"

#include <Eigen/Core>
#include <string>

#include "pamctl/fuzzy/membership.hpp"

namespace pamctl {

namespace {
std::string list_text(const Eigen::VectorXd& v) {
  std::string out = "[";
  for (Eigen::Index i = 0; i < v.size(); ++i) out += (i ? ", " : "") + number_text(v[i]);
  return out + "]";
}
}  // namespace

void ParamTable::add(const Param& p, std::string kind, std::string value, std::string allowed) {
  std::string key;
  for (const auto& s : path_) key += s + ".";
  rows_.push_back({key + std::string(p.key), std::move(kind), std::move(value), std::string(p.unit), std::move(allowed),
                   std::string(p.help)});
}

void ParamTable::number(const Param& p, double& v) { add(p, "number", number_text(v), p.range.describe()); }

void ParamTable::integer(const Param& p, int& v, int lo, int hi) {
  add(p, "integer", std::to_string(v), "an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
}

void ParamTable::boolean(const Param& p, bool& v) { add(p, "yes/no", v ? "true" : "false", "true or false"); }

void ParamTable::choice(const Param& p, std::string& v, const std::vector<std::string>& allowed) {
  std::string a;
  for (const auto& s : allowed) a += (a.empty() ? "" : " | ") + s;
  add(p, "choice", v, a);
}

void ParamTable::joint_vector(const Param& p, Eigen::VectorXd& v) {
  add(p, "per joint", list_text(v), p.range.describe() + " per joint");
}

void ParamTable::joint_matrix(const Param& p, Eigen::MatrixXd& m) {
  std::string text = "[";
  for (Eigen::Index i = 0; i < m.rows(); ++i) text += (i ? ", " : "") + list_text(m.row(i).transpose());
  add(p, "n x n", text + "]", "n rows of n numbers, each " + p.range.describe());
}

void ParamTable::membership_functions(const Param& p, fuzzy::InputPartition& v, std::string_view preset) {
  add(p, "membership functions", std::string(preset) + " (" + std::to_string(v.size()) + " functions)",
      "paper-eq46 | paper-eq46-5 | a list of {name, shape: gaussian | triangular | sigmoid-left | sigmoid-right, "
      "params}");
}

void ParamTable::begin_section(std::string_view key, std::string_view) { path_.emplace_back(key); }

void ParamTable::end_section() {
  if (!path_.empty()) path_.pop_back();
}

}  // namespace pamctl
