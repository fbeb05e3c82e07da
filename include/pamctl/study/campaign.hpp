#pragma once
/// @file campaign.hpp
/// Campaigns (docs/campaigns.md), every part: the file (campaign_file.hpp), the runs and their
/// seeded values (campaign_sampling.hpp), the runs table (campaign_rows.hpp), the executors
/// (campaign_executor.hpp), the result folder (campaign_run.hpp), merge (campaign_merge.hpp), the
/// summary (campaign_summary.hpp) and the figures (campaign_plot.hpp); and the scenario key
/// override they set values with (io/key_override.hpp). An umbrella for the tool and the tests.

#include "pamctl/io/key_override.hpp"
#include "pamctl/study/campaign_executor.hpp"
#include "pamctl/study/campaign_file.hpp"
#include "pamctl/study/campaign_merge.hpp"
#include "pamctl/study/campaign_plot.hpp"
#include "pamctl/study/campaign_rows.hpp"
#include "pamctl/study/campaign_run.hpp"
#include "pamctl/study/campaign_sampling.hpp"
#include "pamctl/study/campaign_summary.hpp"
