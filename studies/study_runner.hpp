#pragma once
// Runs a study into an output folder:
//
//   DIR/study.ini        the resolved study (re-runnable: bagnold study regime-map DIR/study.ini)
//   DIR/cases.csv        one row per finished case, rewritten atomically as each case finishes
//   DIR/regime_map.csv   one row per (series, k*), with the regime   (when every case is done)
//   DIR/boundary.csv     k*_c per series                             (when every case is done)
//   DIR/cases/<id>/      each case's results folder (case.ini, summary.csv, timeseries.csv, checkpoint)
//   DIR/figures/         the plots, when the plotting script can run
//   DIR/study.lock       locked (flock) while a study runs into DIR: a second one is refused
//   DIR/superseded/      earlier runs of hard limit cases whose stiffest soft case changed
//
// Cases run in parallel, `jobs` at a time, the most expensive first. Running the same study into the
// same folder again skips the cases cases.csv already holds (a killed study loses at most the cases
// that were running, and those continue from their checkpoints); a folder that holds a case of the
// same name with different inputs, or a case the study does not have, is refused with InputError
// saying which, so that old and new results never mix; only a hard limit case that changed with its
// series' stiffest soft case (its k*, TC time, beta0) is set aside into superseded/ and run again.
#include <cstddef>
#include <filesystem>
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "common/run_options.hpp"
#include "studies/study_spec.hpp"

namespace bagnold::studies {

struct StudyProgress {
  std::size_t cases_total = 0;
  std::size_t cases_done = 0;                               // finished, in this run or before
  std::vector<std::pair<std::string, RunProgress>> running; // case id and its progress
  double seconds_elapsed = 0.0;
  double seconds_left = 0.0; // estimate
};

// How the processes of one study (MPI ranks) talk; studies/ knows nothing of MPI itself
// (tools/study_mpi.cpp implements this over MPI). Rank 0 owns the folder's tables: the others run
// their share of the cases into their case folders and send each finished case's record to it. Every
// call comes from the thread that called run_study.
struct StudyTransport {
  std::size_t rank = 0;
  std::size_t size = 1;
  std::function<void()> barrier;                        // all ranks
  std::function<void(const std::string&)> send_to_root; // ranks > 0
  std::function<std::vector<std::string>()> receive;    // rank 0: the messages that have arrived
};

struct StudyOptions {
  std::filesystem::path out;
  unsigned jobs = 1;
  std::function<void(const StudyProgress&)> progress; // about once per second; may be empty
  std::function<void(const std::string&)> log;        // one line per finished case, warnings
  std::function<bool()> stop_requested;               // true: running cases checkpoint and stop
  // Set when the study is spread over processes: cases still to run go round-robin (most
  // expensive first) to the ranks.
  const StudyTransport* transport = nullptr;
  std::filesystem::path plot_script; // tools/plot_regime_map.py; empty: no figures
  std::string python = "/usr/bin/python3";
};

struct StudyResult {
  std::size_t cases_total = 0;
  std::size_t cases_reused = 0; // found finished in the folder
  std::size_t cases_run = 0;    // finished by this run
  std::size_t cases_failed = 0; // with status failed (an error), among all
  bool finished = false;        // false: stopped on request, run the same command again to continue
  std::string figures;          // what became of the figures, in words
};

StudyResult run_study(const StudySpec& spec, const StudyOptions& options);

// Writes regime_map.csv, boundary.csv and (if the script can run) the figures from DIR/cases.csv;
// returns what became of the figures.
std::string write_map(const StudySpec& spec, const std::filesystem::path& out, const StudyOptions& options);

} // namespace bagnold::studies
