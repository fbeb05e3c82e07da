/// @file campaign_merge.cpp
/// `pamctl campaign merge` (campaign_merge.hpp): shard results joined into one complete result,
/// made from their rows as a whole campaign's would be.

#include "pamctl/study/campaign_merge.hpp"

#include <chrono>
#include <map>
#include <nlohmann/json.hpp>

#include "campaign_result.hpp"
#include "pamctl/error.hpp"
#include "pamctl/input_file.hpp"
#include "pamctl/study/output.hpp"
#include "pamctl/study/run.hpp"

namespace fs = std::filesystem;

namespace pamctl {

namespace {

using namespace campaign_detail;

// `p` absolute, with symbolic links and "." / ".." resolved as far as it exists.
fs::path resolved_path(const fs::path& p) {
  std::error_code ec;
  fs::path r = fs::weakly_canonical(fs::absolute(p), ec);
  if (ec) r = fs::absolute(p).lexically_normal();
  while (!r.has_filename() && r.has_relative_path()) r = r.parent_path();  // "a/b/" → "a/b"
  return r;
}

// True when `inner` is `outer` or a path inside it (both resolved).
bool path_within(const fs::path& inner, const fs::path& outer) {
  auto i = inner.begin();
  for (auto o = outer.begin(); o != outer.end(); ++o, ++i)
    if (i == inner.end() || *i != *o) return false;
  return true;
}

std::string read_text(const fs::path& p, const std::string& what) { return read_input_bytes(p, what, 1u << 30); }

}  // namespace

CampaignReport merge_campaign(const std::vector<fs::path>& shards, const CampaignOptions& opt) {
  const auto t0 = std::chrono::steady_clock::now();
  if (shards.empty()) throw InputError("campaign merge: name the shard folders to join");
  // The merge goes to a folder of its own: -o naming a shard (or a folder inside one, or one that
  // holds one) would replace a shard it reads, in any spelling (symbolic links, "..", "./").
  const fs::path out_real = resolved_path(opt.out);
  for (const auto& d : shards) {
    const fs::path in = resolved_path(d);
    const bool same = out_real == in, out_inside = !same && path_within(out_real, in),
               holds = !same && !out_inside && path_within(in, out_real);
    if (same || out_inside || holds)
      throw InputError("campaign merge: -o " + opt.out.string() + " is " +
                       (same         ? std::string("the shard ")
                        : out_inside ? std::string("inside the shard ")
                                     : std::string("a folder that holds the shard ")) +
                       d.string() + " (" + in.string() +
                       "), which the merge reads: give the merged result a folder of its own");
  }
  const fs::path first = shards.front();
  const StoredState s0 = read_state(first);
  const std::string text = read_text(first / "campaign.yaml", "campaign file");
  const std::string base = read_text(first / "base.yaml", "base scenario");
  fs::path base_dir = ".";
  try {
    base_dir =
        nlohmann::json::parse(read_text(first / kCampaignJob.state_file, "campaign state")).value("base_dir", ".");
  } catch (const nlohmann::json::exception&) {
  }
  const Campaign c = parse_campaign_with_base(text, (first / "campaign.yaml").string(), first, &base, &base_dir);
  if (c.fingerprint() != s0.fingerprint)
    throw InputError(first.string() + ": its campaign.yaml and base.yaml do not match its " + kCampaignJob.state_file);
  std::map<std::size_t, fs::path> owner;
  std::vector<CampaignRow> rows;
  for (const auto& d : shards) {
    const StoredState st = read_state(d);
    if (st.fingerprint != s0.fingerprint)
      throw InputError(d.string() + ": a shard of another campaign ('" + st.name + "', or other settings) than " +
                       first.string());
    if (!st.complete)
      throw InputError(d.string() + ": an interrupted shard: finish it with pamctl campaign FILE -o " + d.string() +
                       " --shard " + std::to_string(st.shard) + "/" + std::to_string(st.shards) + " --resume");
    for (auto& r : read_rows(c, d / kRuns, false)) {
      if (const auto it = owner.find(r.index); it != owner.end())
        throw InputError(d.string() + ": run " + std::to_string(r.index) + " is also in " + it->second.string() +
                         " (a shard given twice, or shards of different splits)");
      owner[r.index] = d;
      rows.push_back(std::move(r));
    }
  }
  if (rows.size() != c.run_count()) {
    std::string missing;
    std::size_t count = 0;
    for (std::size_t i = 0; i < c.run_count(); ++i)
      if (!owner.count(i) && ++count <= 5) missing += (missing.empty() ? "" : ", ") + std::to_string(i);
    throw InputError("campaign merge: " + std::to_string(count) + " of " + std::to_string(c.run_count()) +
                     " runs are in none of the shards given (runs " + missing + (count > 5 ? ", …" : "") +
                     "): give every shard");
  }
  CampaignOptions o = opt;
  o.shard = 0;
  o.shards = 1;
  OutputDir out(opt.out, opt.force, "campaign", c.name);
  write_inputs(c, out.path());
  CampaignReport rep;
  rep.table = write_complete(c, rows, out.path(), o);
  write_text_file(out.path() / kCampaignJob.state_file, state_text(c, o, true, rows.size()));
  out.commit();
  rep.total = rep.done = rows.size();
  for (const auto& r : rows) rep.failed += failed(r) ? 1 : 0;
  rep.complete = true;
  rep.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return rep;
}

}  // namespace pamctl
