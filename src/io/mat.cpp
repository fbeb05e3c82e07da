/// @file mat.cpp
/// log.mat through matio (include/pamctl/io/mat.hpp). matio copies the data it is given
/// (no MAT_F_DONT_COPY_DATA), and freeing a struct or cell frees its fields.

#include "pamctl/io/mat.hpp"

#include <matio.h>

#include <algorithm>
#include <memory>
#include <stdexcept>

namespace pamctl {

namespace {

struct MatFile {
  mat_t* m = nullptr;
  ~MatFile() {
    if (m) Mat_Close(m);
  }
};
struct Var {
  matvar_t* v = nullptr;
  explicit Var(matvar_t* p) : v(p) {}
  ~Var() {
    if (v) Mat_VarFree(v);
  }
  matvar_t* release() {
    matvar_t* p = v;
    v = nullptr;
    return p;
  }
};

matvar_t* need(matvar_t* v, const char* what) {
  if (!v) throw std::runtime_error(std::string("matio could not create ") + what);
  return v;
}

matvar_t* doubles(const char* name, std::size_t rows, std::size_t cols, const double* data) {
  std::size_t dims[2] = {rows, cols};
  return need(Mat_VarCreate(name, MAT_C_DOUBLE, MAT_T_DOUBLE, 2, dims, const_cast<double*>(data), 0), "a matrix");
}

matvar_t* text(const char* name, const std::string& s) {
  std::size_t dims[2] = {1, s.size()};
  return need(Mat_VarCreate(name, MAT_C_CHAR, MAT_T_UINT8, 2, dims, const_cast<char*>(s.data()), 0), "a string");
}

// The struct takes `value` over; matio returns the field it replaces (none here), ours to free.
void set_field(matvar_t* st, const char* field, matvar_t* value) {
  if (matvar_t* old = Mat_VarSetStructFieldByName(st, field, 0, value)) Mat_VarFree(old);
}

std::string identifier(std::string s) {
  for (char& ch : s)
    if (!((ch >= 'a' && ch <= 'z') || (ch >= 'A' && ch <= 'Z') || (ch >= '0' && ch <= '9') || ch == '_')) ch = '_';
  if (s.empty() || (s[0] >= '0' && s[0] <= '9') || s[0] == '_') s = "s" + s;
  return s;
}

}  // namespace

std::vector<std::pair<std::string, std::vector<std::size_t>>> mat_signal_groups(const std::vector<std::string>& names) {
  std::vector<std::pair<std::string, std::vector<std::size_t>>> groups;
  for (std::size_t c = 0; c < names.size(); ++c) {
    const std::string& n = names[c];
    if (n == "t") continue;
    std::string g;
    if (const auto dot = n.find('.'); dot != std::string::npos)
      g = n.substr(0, dot);
    else {
      g = n;
      while (g.size() > 1 && g.back() >= '0' && g.back() <= '9') g.pop_back();
    }
    g = identifier(g);
    if (g == "metrics" || g == "config") g += "_signals";  // the file's other variables
    auto it = std::find_if(groups.begin(), groups.end(), [&](const auto& e) { return e.first == g; });
    if (it == groups.end()) {
      groups.push_back({g, {}});
      it = groups.end() - 1;
    }
    it->second.push_back(c);
  }
  return groups;
}

void write_log_mat(const std::filesystem::path& file, const SignalLog& log, const Metrics* metrics,
                   const std::string& config_yaml, const std::string& scenario_name) {
  const auto fail = [&](const std::string& why) { throw std::runtime_error(file.string() + ": " + why); };
  const std::size_t n = log.rows();
  std::vector<double> time(n);
  const std::size_t tcol = log.index("t");
  for (std::size_t k = 0; k < n; ++k) time[k] = log.at(k, tcol);
  std::filesystem::remove(file);
  MatFile mf;
  mf.m = Mat_CreateVer(file.c_str(), "pamctl log (MATLAB 5.0 MAT-file, written by matio)", MAT_FT_MAT5);
  if (!mf.m) fail("matio cannot create the file");
  const auto write = [&](matvar_t* v) {
    Var guard(v);
    if (Mat_VarWrite(mf.m, v, MAT_COMPRESSION_NONE) != 0) fail("matio cannot write variable " + std::string(v->name));
  };
  std::size_t one[2] = {1, 1};
  for (const auto& [name, cols] : mat_signal_groups(log.names())) {
    const std::size_t m = cols.size();
    std::vector<double> values(n * m);  // column-major N × M
    for (std::size_t j = 0; j < m; ++j)
      for (std::size_t k = 0; k < n; ++k) values[j * n + k] = log.at(k, cols[j]);
    const char* sig_fields[] = {"values", "dimensions", "label", "labels"};
    Var sig(need(Mat_VarCreateStruct(nullptr, 2, one, sig_fields, 4), "a struct"));
    set_field(sig.v, "values", doubles(nullptr, n, m, values.data()));
    const double dim = static_cast<double>(m);
    set_field(sig.v, "dimensions", doubles(nullptr, 1, 1, &dim));
    set_field(sig.v, "label", text(nullptr, name));
    std::size_t cdims[2] = {1, m};
    Var cell(need(Mat_VarCreate(nullptr, MAT_C_CELL, MAT_T_CELL, 2, cdims, nullptr, 0), "a cell"));
    for (std::size_t j = 0; j < m; ++j) {
      if (matvar_t* old = Mat_VarSetCell(cell.v, static_cast<int>(j), text(nullptr, log.names()[cols[j]])))
        Mat_VarFree(old);
    }
    set_field(sig.v, "labels", cell.release());
    const char* fields[] = {"time", "signals", "blockName"};
    Var st(need(Mat_VarCreateStruct(name.c_str(), 2, one, fields, 3), "a struct"));
    set_field(st.v, "time", doubles(nullptr, n, 1, time.data()));
    set_field(st.v, "signals", sig.release());
    set_field(st.v, "blockName", text(nullptr, "pamctl/" + scenario_name));
    write(st.release());
  }
  if (metrics) {
    const char* fields[] = {"window_from", "window_to", "samples",         "rmse",    "max_abs_e", "iae",
                            "itae",        "energy",    "total_variation", "tv_rate", "hf_ratio",  "rms_s"};
    Var st(need(Mat_VarCreateStruct("metrics", 2, one, fields, 12), "a struct"));
    set_field(st.v, "window_from", doubles(nullptr, 1, 1, &metrics->window_from));
    set_field(st.v, "window_to", doubles(nullptr, 1, 1, &metrics->window_to));
    const double samples = static_cast<double>(metrics->samples);
    set_field(st.v, "samples", doubles(nullptr, 1, 1, &samples));
    const auto row = [&](const char* f, double JointMetrics::*member) {
      std::vector<double> v;
      for (const auto& j : metrics->joints) v.push_back(j.*member);
      set_field(st.v, f, doubles(nullptr, 1, v.size(), v.data()));
    };
    row("rmse", &JointMetrics::rmse);
    row("max_abs_e", &JointMetrics::max_abs_e);
    row("iae", &JointMetrics::iae);
    row("itae", &JointMetrics::itae);
    row("energy", &JointMetrics::energy);
    row("total_variation", &JointMetrics::total_variation);
    row("tv_rate", &JointMetrics::tv_rate);
    row("hf_ratio", &JointMetrics::hf_ratio);
    row("rms_s", &JointMetrics::rms_s);
    write(st.release());
  }
  write(text("config", config_yaml));
}

}  // namespace pamctl
