#pragma once
/// @file param_table.hpp
/// `ParamTable`: a controller's declared parameters as rows (`pamctl controllers TYPE`, the
/// registry's controller_parameters), by visiting its Config's visit_params (params.hpp). Apart
/// from params.hpp because a row of membership functions reads the fuzzy partition (fuzzy/ sits
/// above the base room).

#include <string>
#include <string_view>
#include <vector>

#include "pamctl/params.hpp"

namespace pamctl {

/// Every parameter as a row: key path, kind, default, unit, allowed values, help.
struct ParamRow {
  std::string key;    ///< "projection.sigma_max"
  std::string kind;   ///< "number", "per joint", "n x n", "integer", "yes/no", "choice", "membership functions"
  std::string value;  ///< the default, as YAML text
  std::string unit;
  std::string allowed;
  std::string help;
};

class ParamTable final : public ParamVisitor {
 public:
  void number(const Param& p, double& v) override;
  void integer(const Param& p, int& v, int lo, int hi) override;
  void boolean(const Param& p, bool& v) override;
  void choice(const Param& p, std::string& v, const std::vector<std::string>& allowed) override;
  using ParamVisitor::choice;
  void joint_vector(const Param& p, Eigen::VectorXd& v) override;
  void joint_matrix(const Param& p, Eigen::MatrixXd& m) override;
  void membership_functions(const Param& p, fuzzy::InputPartition& v, std::string_view preset) override;
  void begin_section(std::string_view key, std::string_view help) override;
  void end_section() override;
  [[nodiscard]] const std::vector<ParamRow>& rows() const noexcept { return rows_; }

 private:
  void add(const Param& p, std::string kind, std::string value, std::string allowed);
  std::vector<std::string> path_;
  std::vector<ParamRow> rows_;
};

}  // namespace pamctl
