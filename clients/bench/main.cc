// atom-bench: reproduces the AToM paper's experiments — closed-loop rounds of the three
// scenarios with every predictor feeding the sampling MPC — and evaluates predictors on real
// pedestrians (ETH/UCY).
//
//   atom-bench --scenario NAME|all|PATH [--predictors atom,game_static,cv,sf]
//              [--planner sampling_mpc|go_to_goal|mlp [--mlp-weights FILE]] [--seeds K] [--seed S] [--rounds N] [--jobs
//              J]
//              [--human-noise SIGMA]
//              [--out DIR] [--no-plots] [--server ADDR [--auth-token-file F] [--tls-ca F]]
//              [--render DIR [--render-rounds first,middle,last] [--render-width PX]]
//              [--predictor-server ADDR [--predictor-auth-token-file F] [--predictor-tls-ca F]]
//   atom-bench --dataset DIR [--predictors cv,sf,atom] [--goals heading,track_end]
//              [--max-windows N] [--jobs J] [--out DIR]
//   atom-bench --list-scenarios
//
// NAME is a built-in scenario (env/scenario_loader.h BuiltinScenarioNames; all = every one, in
// that order); --list-scenarios prints their names, one per line, and exits.
//
// Closed loop: progress with ETA on stderr; the per-round table, the paper-style comparison
// and the claims on stdout; DIR/metrics.csv (one row per scenario × predictor × seed × round),
// DIR/summary.json (means and 95% CIs over seeds), DIR/episodes.jsonl (every step, every
// prediction, θ̂), DIR/rounds.jsonl, and PNG plots (clients/bench/plots.py, matplotlib, run as
// `/usr/bin/python3 SCRIPT STAGING_DIR` without a shell) — replacing the previous run's files as
// one set, listed in DIR/manifest.json (the rule: clients/bench/output_dir.h). --server runs the same loop through
// atomd's services (the metrics are byte-identical); --render draws the frames of chosen rounds
// (clients/bench/render_frames.h). --predictor-server takes the predictors from another
// PredictorService (an external one, e.g. clients/python/examples/external_predictor.py) while env
// and planner stay with --server (or in process); remote predictor names are checked against that
// server's ListPredictors, which also says which report a belief (clients/bench/remote_parts.h).
// --human-noise σ puts position noise of σ m per axis on every scripted human's every step (the
// scenario field noise_std; clients/bench/experiment.h), so each of the --seeds K is another
// world and the summary's 95% intervals, and the claims read on them, are over K noisy worlds.
// --planner mlp runs a trained policy (clients/python/examples/train_ppo.py exports it;
// clients/bench/mlp_policy.h) with the predictor its weights name ("none" if it was trained
// without predictions).
// Exit status: 0 on success, 1 on a run error (a failed plot or render, stdout not writable), 2
// on bad arguments (every numeric flag is range-checked; --out must be a writable folder before
// the run starts).
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <filesystem>
#include <limits>
#include <iostream>
#include <map>
#include <set>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "absl/status/status.h"
#include "absl/strings/ascii.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "absl/strings/str_split.h"
#include "atom/predictors.h"
#include "clients/bench/dataset_mode.h"
#include "clients/bench/experiment.h"
#include "clients/bench/mlp_policy.h"
#include "clients/bench/output.h"
#include "clients/bench/output_dir.h"
#include "clients/bench/remote_parts.h"
#include "clients/bench/render_frames.h"
#include "clients/bench/summary.h"
#include "clients/cpp/connection.h"
#include "env/scenario_loader.h"

extern char** environ;

namespace atom::bench {
namespace {

constexpr char kPython[] = "/usr/bin/python3";
constexpr int kMaxSeeds = 10000;
constexpr int kMaxRounds = 10000;  // the scenario's own count is checked by the run
constexpr int kMaxWindows = 1000000;
constexpr double kMaxPriorSpeed = 20.0;       // m/s
constexpr double kMaxPriorDistance = 20.0;    // m
constexpr double kMaxProcessSd = 5.0;         // m/s or m, per observation
constexpr double kMaxNoiseFromTracks = 10.0;  // --noise-from-tracks C
constexpr double kMaxExtrapolateBelow = 2.0;  // m/s, --extrapolate-below: above walking pace

// A CLI11 check of a real-valued flag: a finite number in [low, high] ((low, high] if
// `low_open`). "nan", "inf" and numbers beyond double's range are refused — CLI::PositiveNumber
// lets NaN through, which then failed later under another flag's name. CLI11 prefixes the
// message with the flag's name.
CLI::Validator FiniteIn(double low, double high, bool low_open) {
  return CLI::Validator(
      [=](std::string& text) -> std::string {
        double v = 0.0;
        if (!absl::SimpleAtod(text, &v) || !std::isfinite(v))
          return absl::StrCat("'", text, "' is not a finite number");
        if (!((low_open ? v > low : v >= low) && v <= high)) {
          return absl::StrCat(text, " is not in ", low_open ? "(" : "[", low, ", ", high, "]");
        }
        return std::string();
      },
      absl::StrCat("NUMBER in ", low_open ? "(" : "[", low, ", ", high, "]"));
}

// A CLI11 check of an unsigned flag: decimal digits only (CLI11 reads "-1" into a uint64 as
// 2^64 - 1).
CLI::Validator Unsigned() {
  return CLI::Validator(
      [](std::string& text) -> std::string {
        std::uint64_t v = 0;
        if (text.empty() || !absl::ascii_isdigit(static_cast<unsigned char>(text.front())) ||
            !absl::SimpleAtoi(text, &v)) {
          return absl::StrCat("'", text, "' is not an integer in [0, 2^64 - 1]");
        }
        return std::string();
      },
      "UINT64");
}

struct Args {
  std::string scenario = "all";
  std::string predictors = "atom,game_static,cv,sf";
  std::string planner = "sampling_mpc";
  bool predictors_given = false;
  std::string mlp_weights;
  int seeds = 1;
  std::uint64_t seed = 0;
  int rounds = 0;
  int jobs = 2;
  std::string out = "out/bench";
  bool plots = true;
  std::string plot_script = ATOM_PLOT_SCRIPT;
  std::string dynamics = "single_integrator";
  std::string nash = "open_loop";
  std::string dataset;
  std::string goals = "heading,track_end";
  int max_windows = 0;
  DatasetPrior prior;
  int local_games = -1;              // --local-games; unset: kDefaultLocalGameNeighbours (closed loop), 0 (--dataset)
  double process_sd_vmax = 0.0;      // --process-sd-vmax, if given
  double process_sd_distance = 0.0;  // --process-sd-distance, if given
  double noise_from_tracks = 0.0;    // --noise-from-tracks, if given
  bool train_scenes = false;
  std::string server;
  std::string auth_token_file;
  std::string tls_ca;
  std::string predictor_server;  // --predictor-server, with its own token and CA
  std::string predictor_auth_token_file;
  std::string predictor_tls_ca;
  std::string render;
  std::string render_rounds = "first,middle,last";
  int render_width = 640;
  std::optional<double> human_noise;
  std::vector<std::string> command;  // argv, for the manifest
};

std::vector<std::string> SplitList(const std::string& s) {
  std::vector<std::string> out;
  for (absl::string_view part : absl::StrSplit(s, ',', absl::SkipEmpty())) out.emplace_back(part);
  return out;
}

// A one-line progress bar with ETA, redrawn in place on a terminal, logged per 10% otherwise.
class Progress {
 public:
  Progress() : tty_(::isatty(STDERR_FILENO) != 0), start_(std::chrono::steady_clock::now()) {}
  void Update(const RunLabels& labels, const RoundResult& round, int done, int total) {
    const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
    const double eta = done > 0 ? elapsed * (total - done) / done : 0.0;
    const int width = 30, filled = total > 0 ? width * done / total : width;
    const std::string bar = std::string(filled, '#') + std::string(width - filled, '.');
    const std::string line = absl::StrFormat("[%s] %3d%% %d/%d rounds  %s/%s r%d  elapsed %.0fs  ETA %.0fs", bar,
                                             total > 0 ? 100 * done / total : 100, done, total, labels.scenario,
                                             labels.predictor, round.round + 1, elapsed, eta);
    if (tty_) {
      std::cerr << "\r" << line << (done == total ? "\n" : "") << std::flush;
    } else if (done == total || 10 * done / total != 10 * (done - 1) / total) {
      std::cerr << line << "\n";
    }
  }

 private:
  bool tty_;
  std::chrono::steady_clock::time_point start_;
};

// A connection to `address` with the bearer token in `token_file` and TLS verified with `tls_ca`
// (each optional).
absl::StatusOr<std::shared_ptr<client::Connection>> Connect(const std::string& address, const std::string& token_file,
                                                            const std::string& tls_ca) {
  client::ClientOptions options;
  options.address = address;
  if (!token_file.empty()) {
    absl::StatusOr<std::string> token = client::ReadTextFile(token_file);
    if (!token.ok()) return token.status();
    options.auth_token = std::string(absl::StripAsciiWhitespace(*token));
  }
  if (!tls_ca.empty()) {
    absl::StatusOr<std::string> ca = client::ReadTextFile(tls_ca);
    if (!ca.ok()) return ca.status();
    options.tls = true;
    options.tls_root_certs_pem = *std::move(ca);
  }
  return client::Connection::Create(options);
}

absl::StatusOr<std::shared_ptr<client::Connection>> ConnectToServer(const Args& args) {
  absl::StatusOr<std::shared_ptr<client::Connection>> connection =
      Connect(args.server, args.auth_token_file, args.tls_ca);
  if (!connection.ok()) return connection.status();
  if (absl::Status s = CheckServer(*connection); !s.ok()) return s;
  return connection;
}

// The remote predictors' part of the config: with --predictor-server the runs' predictors are
// sessions there, and with it or --server the names and traits come from that server's
// ListPredictors. nullopt to go on, else the exit status.
std::optional<int> UseRemotePredictors(const Args& args, std::shared_ptr<client::Connection> server,
                                       ExperimentConfig* config) {
  std::shared_ptr<client::Connection> predictors = std::move(server);
  const std::string& address = args.predictor_server.empty() ? args.server : args.predictor_server;
  const char* flag = args.predictor_server.empty() ? "--server" : "--predictor-server";
  if (!args.predictor_server.empty()) {
    absl::StatusOr<std::shared_ptr<client::Connection>> connection =
        Connect(args.predictor_server, args.predictor_auth_token_file, args.predictor_tls_ca);
    if (!connection.ok()) {
      std::cerr << "atom-bench: --predictor-server " << address << ": " << connection.status().message() << "\n";
      return 2;
    }
    predictors = *std::move(connection);
  }
  absl::StatusOr<PredictorCatalog> catalog =
      RemotePredictorCatalog(predictors, absl::StrCat("the server at ", address));
  if (!catalog.ok()) {
    std::cerr << "atom-bench: " << flag << " " << address << ": " << catalog.status().message() << "\n";
    return catalog.status().code() == absl::StatusCode::kInvalidArgument ? 2 : 1;
  }
  if (!args.predictors_given && args.planner != "mlp") {  // default: every kind the server offers
    config->predictors.clear();
    for (const PredictorTraits& t : catalog->kinds) config->predictors.push_back(t.kind);
  }
  config->catalog = *std::move(catalog);
  if (!args.predictor_server.empty()) {
    config->make_parts =
        WithRemotePredictor(config->make_parts ? config->make_parts : RunPartsFactory(LocalRunParts), predictors);
  }
  return std::nullopt;
}

int RenderFrames(const Args& args, const std::vector<RunResult>& runs,
                 const std::map<std::string, env::ScenarioSpec>& scenarios) {
  env::RenderOptions options;
  options.width = args.render_width;
  int frames = 0, gifs = 0;
  for (const RunResult& run : runs) {
    const env::ScenarioSpec& scenario = scenarios.at(run.labels.scenario);
    absl::StatusOr<std::vector<int>> rounds =
        ParseRenderRounds(args.render_rounds, static_cast<int>(scenario.rounds.size()));
    absl::StatusOr<std::vector<RenderedRound>> rendered =
        rounds.ok() ? RenderRun(run, scenario, *rounds, options, args.render) : rounds.status();
    if (!rendered.ok()) {
      std::cerr << "atom-bench: --render: " << rendered.status().message() << "\n";
      return 1;
    }
    for (const RenderedRound& r : *rendered) {
      frames += r.frames;
      gifs += r.gif.empty() ? 0 : 1;
    }
  }
  const std::string tool = GifTool();
  std::cout << "rendered " << frames << " frames into " << args.render << "; "
            << (tool.empty() ? std::string("no GIFs (install Debian's ffmpeg or imagemagick for them)")
                             : absl::StrCat(gifs, " GIFs with ", tool))
            << "\n";
  return 0;
}

// Runs `python3 SCRIPT DIR` as a child without a shell (the paths are argv elements, never parsed
// as shell text) and waits for it. OK if it exited with status 0; otherwise how it ended.
absl::Status RunPlotScript(const std::filesystem::path& script, const std::filesystem::path& dir) {
  const std::vector<std::string> args = {kPython, script.string(), dir.string()};
  std::vector<char*> argv;
  for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  pid_t pid = -1;
  if (const int rc = posix_spawn(&pid, kPython, nullptr, nullptr, argv.data(), environ); rc != 0) {
    return absl::InternalError(absl::StrCat("cannot start ", kPython, ": ", std::strerror(rc)));
  }
  int status = 0;
  while (waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) return absl::InternalError(absl::StrCat("waiting for ", kPython, ": ", std::strerror(errno)));
  }
  if (WIFEXITED(status) && WEXITSTATUS(status) == 0) return absl::OkStatus();
  const std::string how = WIFEXITED(status)     ? absl::StrCat("exited with status ", WEXITSTATUS(status))
                          : WIFSIGNALED(status) ? absl::StrCat("was killed by signal ", WTERMSIG(status), " (",
                                                               strsignal(WTERMSIG(status)), ")")
                                                : std::string("ended abnormally");
  return absl::InternalError(absl::StrCat(kPython, " ", script.string(), " ", how));
}

int RunClosedLoop(const Args& args) {
  ExperimentConfig config;
  config.scenarios = args.scenario == "all" ? env::BuiltinScenarioNames() : std::vector<std::string>{args.scenario};
  config.predictors = SplitList(args.predictors);
  config.planner = args.planner;
  if (args.planner == "mlp") {
    if (args.mlp_weights.empty()) {
      std::cerr << "atom-bench: --planner mlp needs --mlp-weights FILE\n";
      return 2;
    }
    absl::StatusOr<MlpWeights> weights = LoadMlpWeights(args.mlp_weights);
    if (!weights.ok()) {
      std::cerr << "atom-bench: --mlp-weights: " << weights.status().message() << "\n";
      return 2;
    }
    const std::string needed = weights->predictor.empty() ? "none" : weights->predictor;
    if (!args.predictors_given) {
      config.predictors = {needed};
    } else if (!weights->predictor.empty() && config.predictors != std::vector<std::string>{needed}) {
      std::cerr << "atom-bench: --mlp-weights " << args.mlp_weights << " was trained with '" << needed
                << "' predictions: run it with --predictors " << needed << " (or leave --predictors out)\n";
      return 2;
    }
    if (weights->prediction_horizon > 0) config.horizon = weights->prediction_horizon;
    config.planner = absl::StrCat("mlp:", args.mlp_weights);
  } else if (!args.mlp_weights.empty()) {
    std::cerr << "atom-bench: --mlp-weights applies to --planner mlp\n";
    return 2;
  }
  config.seeds = args.seeds;
  config.first_seed = args.seed;
  config.rounds = args.rounds;
  config.jobs = args.jobs;
  config.human_noise = args.human_noise;
  absl::StatusOr<DynamicsKind> dynamics = ParseDynamicsKind(args.dynamics);
  if (!dynamics.ok()) {
    std::cerr << "atom-bench: --dynamics: " << dynamics.status().message() << "\n";
    return 2;
  }
  config.predictor_config.atom.dynamics = *dynamics;
  if (args.nash != "open_loop" && args.nash != "feedback") {
    std::cerr << "atom-bench: --nash: '" << args.nash << "' (open_loop, feedback)\n";
    return 2;
  }
  config.predictor_config.atom.solver.nash = args.nash == "feedback" ? NashKind::kFeedback : NashKind::kOpenLoop;
  // Crowds (more than k + 1 agents) as local games; smaller scenes are the joint game, exactly.
  config.predictor_config.atom.local_game_neighbours =
      args.local_games >= 0 ? args.local_games : kDefaultLocalGameNeighbours;
  std::shared_ptr<client::Connection> server;
  if (!args.server.empty()) {
    absl::StatusOr<std::shared_ptr<client::Connection>> connection = ConnectToServer(args);
    if (!connection.ok()) {
      std::cerr << "atom-bench: --server " << args.server << ": " << connection.status().message() << "\n";
      return connection.status().code() == absl::StatusCode::kInvalidArgument ? 2 : 1;
    }
    server = *std::move(connection);
    config.make_parts = RemoteRunParts(server);
  }
  if (!args.server.empty() || !args.predictor_server.empty()) {
    if (std::optional<int> exit = UseRemotePredictors(args, server, &config)) return *exit;
  }
  std::map<std::string, env::ScenarioSpec> render_scenarios;  // by ScenarioSpec::name
  if (!args.render.empty()) {
    for (const std::string& source : config.scenarios) {
      absl::StatusOr<env::ScenarioSpec> spec = env::LoadScenario(source);
      if (!spec.ok()) {
        std::cerr << "atom-bench: " << spec.status().message() << "\n";
        return 2;
      }
      if (absl::Status s = ParseRenderRounds(args.render_rounds, static_cast<int>(spec->rounds.size())).status();
          !s.ok()) {
        std::cerr << "atom-bench: " << s.message() << "\n";
        return 2;
      }
      render_scenarios.emplace(spec->name, *std::move(spec));
    }
  }
  std::filesystem::path plot_script;
  if (args.plots) {
    std::error_code ec;
    plot_script = std::filesystem::absolute(args.plot_script, ec);  // never read by python as an option
    if (ec || !std::filesystem::is_regular_file(plot_script, ec)) {
      std::cerr << "atom-bench: --plot-script '" << args.plot_script << "': no such file (or give --no-plots)\n";
      return 2;
    }
    if (::access(kPython, X_OK) != 0) {
      std::cerr << "atom-bench: the plots need " << kPython << " (with matplotlib): " << std::strerror(errno)
                << "; give --no-plots\n";
      return 2;
    }
  }
  if (!args.render.empty()) {
    std::error_code ec;
    std::filesystem::create_directories(args.render, ec);
    if (ec || !std::filesystem::is_directory(args.render, ec) || ::access(args.render.c_str(), W_OK) != 0) {
      std::cerr << "atom-bench: --render '" << args.render << "': cannot create or write the folder"
                << (ec ? absl::StrCat(": ", ec.message()) : std::string()) << "\n";
      return 2;
    }
  }
  // The output folder is checked (and locked) before the run, not found unwritable after it.
  absl::StatusOr<std::unique_ptr<OutputDir>> out_dir = OutputDir::Open(args.out, "closed_loop", args.command);
  if (!out_dir.ok()) {
    std::cerr << "atom-bench: " << out_dir.status().message() << "\n";
    return 2;
  }
  for (const std::string& name : (*out_dir)->removed_leftovers()) {
    std::cerr << "atom-bench: removed " << name << " (left by an interrupted run) from " << args.out << "\n";
  }

  Progress progress;
  absl::StatusOr<std::vector<RunResult>> runs = RunExperiment(
      config,
      [&](const RunLabels& l, const RoundResult& r, int done, int total) { progress.Update(l, r, done, total); });
  if (!runs.ok()) {
    std::cerr << "atom-bench: " << runs.status().message() << "\n";
    return runs.status().code() == absl::StatusCode::kInvalidArgument ? 2 : 1;
  }

  std::string csv = MetricsCsvHeader(), episodes, rounds_jsonl, table = TableHeader();
  for (const RunResult& run : *runs) {
    for (const RoundResult& round : run.rounds) {
      absl::StrAppend(&csv, MetricsCsvRow(run.labels, round));
      absl::StrAppend(&episodes, EpisodeJsonLines(run.labels, run.spec, round));
      absl::StrAppend(&rounds_jsonl, RoundJsonLine(run.labels, round));
      if (run.labels.seed == args.seed) absl::StrAppend(&table, TableRow(run.labels, round));
    }
  }
  nlohmann::json summary = Summarize(*runs);
  if (args.human_noise) summary["human_noise"] = *args.human_noise;
  const std::string noise =
      args.human_noise ? absl::StrFormat(", scripted humans' position noise σ = %g m", *args.human_noise) : "";
  std::cout << "Per round (seed " << args.seed << "):\n"
            << table << "(* = goal not reached: time to goal is the round's duration)\n"
            << "\nComparison (mean ± 95% CI over " << args.seeds << " seed" << (args.seeds == 1 ? "" : "s") << noise
            << "):" << ComparisonTable(summary) << "\nClaims of the paper:\n"
            << ClaimsReport(summary);

  // The data files and the plots go into the staging folder, then into --out as one set.
  OutputDir& out = **out_dir;
  const std::set<std::string> data_files = {"metrics.csv", "summary.json", "episodes.jsonl", "rounds.jsonl"};
  for (const auto& [file, contents] : {std::pair<std::string, std::string>{"metrics.csv", csv},
                                       {"summary.json", summary.dump(2) + "\n"},
                                       {"episodes.jsonl", episodes},
                                       {"rounds.jsonl", rounds_jsonl}}) {
    if (absl::Status s = out.Write(file, contents); !s.ok()) {
      std::cerr << "atom-bench: " << s.message() << "\n";
      return 1;
    }
  }
  int rc = 0;
  bool plotted = false;
  if (args.plots) {
    std::cout << std::flush;  // the script's output must follow ours, not land inside it
    if (absl::Status s = RunPlotScript(plot_script, std::filesystem::absolute(out.staging())); !s.ok()) {
      std::cerr << "atom-bench: plotting failed: " << s.message() << "; the data files are complete, without plots\n";
      rc = 1;
    } else {
      plotted = true;
    }
  }
  absl::StatusOr<std::vector<std::string>> committed = out.Commit(plotted ? nullptr : &data_files);
  if (!committed.ok()) {
    std::cerr << "atom-bench: " << committed.status().message() << "\n";
    return 1;
  }
  std::cout << "\nwrote " << (out.dir() / "metrics.csv").string() << ", summary.json, episodes.jsonl, rounds.jsonl"
            << (committed->size() > data_files.size()
                    ? absl::StrCat(" and ", committed->size() - data_files.size(), " plots")
                    : std::string())
            << " (listed in " << (out.dir() / OutputDir::kManifest).string() << ")\n";
  if (!args.render.empty()) {
    if (int render_rc = RenderFrames(args, *runs, render_scenarios); render_rc != 0) rc = render_rc;
  }
  return rc;
}

// stdout is where the tables go: a failed write (a full disk, /dev/full, a closed pipe) must not
// end in exit status 0.
int CheckStdout(int rc) {
  std::cout.flush();
  if (!std::cout.good() || std::fflush(stdout) != 0 || std::ferror(stdout) != 0) {
    std::cerr << "atom-bench: cannot write to stdout: " << std::strerror(errno) << "\n";
    return rc == 0 ? 1 : rc;
  }
  return rc;
}

}  // namespace
}  // namespace atom::bench

int Main(int argc, char** argv) {
  using atom::bench::FiniteIn;
  atom::bench::Args args;
  args.command.assign(argv, argv + argc);
  CLI::App app{"atom-bench: the AToM paper's experiments (closed loop) and real-pedestrian evaluation (--dataset)"};
  app.add_option("--scenario", args.scenario,
                 absl::StrCat("a built-in scenario (", absl::StrJoin(atom::env::BuiltinScenarioNames(), ", "),
                              "), all of them, or a .textproto path"))
      ->capture_default_str();
  bool list_scenarios = false;
  app.add_flag("--list-scenarios", list_scenarios, "print the built-in scenarios' names, one per line, and exit");
  app.add_option("--predictors", args.predictors,
                 absl::StrCat("comma-separated: ", absl::StrJoin(atom::PredictorKinds(), ", "),
                              " (none: no predictor); with --server or --predictor-server the kinds that server's "
                              "ListPredictors offers (default: all of them)"))
      ->capture_default_str();
  app.add_option("--planner", args.planner, "robot planner: sampling_mpc, go_to_goal or mlp (a trained policy)")
      ->capture_default_str();
  app.add_option("--mlp-weights", args.mlp_weights, "--planner mlp: the policy's JSON weights (train_ppo.py)")
      ->check(CLI::ExistingFile);
  app.add_option("--seeds", args.seeds, "runs per scenario and predictor (seeds S, S+1, ...)")
      ->check(CLI::Range(1, atom::bench::kMaxSeeds))
      ->capture_default_str();
  app.add_option("--seed", args.seed, "first run seed (each round derives its own)")
      ->check(atom::bench::Unsigned())
      ->capture_default_str();
  double human_noise = 0.0;
  app.add_option("--human-noise", human_noise,
                 "position noise (m per axis, every step) of every scripted human; with --seeds K: K noisy worlds")
      ->check(FiniteIn(0.0, atom::bench::kMaxHumanNoise, /*low_open=*/false));
  app.add_option("--rounds", args.rounds, "rounds per run from round 1 (default: all)")
      ->check(CLI::Range(0, atom::bench::kMaxRounds));
  app.add_option("--jobs", args.jobs, "runs (or dataset windows) in parallel")
      ->check(CLI::Range(1, 64))
      ->capture_default_str();
  app.add_option("--out", args.out, "output directory")->capture_default_str();
  app.add_option("--dynamics", args.dynamics,
                 "the game's dynamics (atom, game_static): single_integrator, "
                 "double_integrator, unicycle")
      ->capture_default_str();
  app.add_option("--nash", args.nash, "the game's equilibrium (atom, game_static): open_loop, feedback")
      ->capture_default_str();
  app.add_flag("!--no-plots", args.plots, "do not draw the PNG plots");
  app.add_option("--plot-script", args.plot_script, "the plotting script")->capture_default_str();
  app.add_option("--dataset", args.dataset, "evaluate predictors on an ETH/UCY folder instead of the closed loop");
  app.add_option("--goals", args.goals, "--dataset: goal sources for atom/sf: heading, track_end")
      ->capture_default_str();
  app.add_option("--max-windows", args.max_windows, "--dataset: evenly spaced windows per scene (0: all)")
      ->check(CLI::Range(0, atom::bench::kMaxWindows));
  app.add_option("--prior-vmax", args.prior.v_max, "--dataset: AToM prior speed limit of a pedestrian (m/s)")
      ->check(FiniteIn(0.0, atom::bench::kMaxPriorSpeed, /*low_open=*/true))
      ->capture_default_str();
  app.add_option(
         "--local-games", args.local_games,
         absl::StrCat("atom/game_static: local interaction games with K neighbours on scenes of more than K + 1 "
                      "agents (0: the joint game; default ",
                      atom::kDefaultLocalGameNeighbours,
                      "); --dataset: whole windows through them instead of sub-scenes (default 0)"))
      ->check(CLI::Range(0, 63));
  app.add_option("--prior-distance", args.prior.preferred_distance, "--dataset: AToM prior preferred distance (m)")
      ->check(FiniteIn(0.0, atom::bench::kMaxPriorDistance, /*low_open=*/false))
      ->capture_default_str();
  app.add_option("--process-sd-vmax", args.process_sd_vmax,
                 absl::StrCat("--dataset: AToM's UKF process noise on v_max per observation (m/s; default ",
                              atom::AtomPredictorParams().process_sd.v_max, ")"))
      ->check(FiniteIn(0.0, atom::bench::kMaxProcessSd, /*low_open=*/false));
  app.add_option("--process-sd-distance", args.process_sd_distance,
                 absl::StrCat("--dataset: AToM's UKF process noise on the preferred distance per observation (m; "
                              "default ",
                              atom::AtomPredictorParams().process_sd.preferred_distance, ")"))
      ->check(FiniteIn(0.0, atom::bench::kMaxProcessSd, /*low_open=*/false));
  app.add_option("--noise-from-tracks", args.noise_from_tracks,
                 "--dataset: AToM's measurement noise from each window's observed tracks: position sd = C x their "
                 "roughness (median RMS second difference of the walkers' positions), velocity sd = sqrt(2) x that "
                 "/ dt; 0: the fixed defaults")
      ->check(FiniteIn(0.0, atom::bench::kMaxNoiseFromTracks, /*low_open=*/false));
  app.add_option("--extrapolate-below", args.prior.extrapolate_below,
                 "--dataset: atom, game_static and sf predict the people slower than this (m/s) at the last "
                 "observation by constant velocity, as cv does, instead of by their own model; 0: off")
      ->check(FiniteIn(0.0, atom::bench::kMaxExtrapolateBelow, /*low_open=*/false));
  app.add_flag("--train-scenes", args.train_scenes,
               "--dataset: also evaluate the train-only recordings (zara3, uni_examples), outside the mean rows");
  app.add_option("--server", args.server, "run the closed loop through atomd at host:port (env, predictor, planner)");
  app.add_option("--auth-token-file", args.auth_token_file, "--server: file holding the bearer token")
      ->check(CLI::ExistingFile);
  app.add_option("--tls-ca", args.tls_ca, "--server: TLS with this CA certificate (PEM)")->check(CLI::ExistingFile);
  app.add_option("--predictor-server", args.predictor_server,
                 "take the predictors from this PredictorService at host:port (e.g. an external one) instead; env "
                 "and planner stay with --server, or in process");
  app.add_option("--predictor-auth-token-file", args.predictor_auth_token_file,
                 "--predictor-server: file holding its bearer token")
      ->check(CLI::ExistingFile);
  app.add_option("--predictor-tls-ca", args.predictor_tls_ca, "--predictor-server: TLS with this CA certificate (PEM)")
      ->check(CLI::ExistingFile);
  app.add_option("--render", args.render, "write one PNG per step of the chosen rounds into this folder (and GIFs)");
  app.add_option("--render-rounds", args.render_rounds, "--render: first, middle, last, all or 1-based round numbers")
      ->capture_default_str();
  app.add_option("--render-width", args.render_width, "--render: frame width in pixels")
      ->check(CLI::Range(16, atom::env::kMaxRenderSide))
      ->capture_default_str();
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  if (list_scenarios) {
    for (const std::string& name : atom::env::BuiltinScenarioNames()) std::cout << name << "\n";
    return atom::bench::CheckStdout(0);
  }
  args.predictors_given = app.count("--predictors") > 0;
  if (args.predictor_server.empty() && (!args.predictor_auth_token_file.empty() || !args.predictor_tls_ca.empty())) {
    std::cerr << "atom-bench: --predictor-auth-token-file and --predictor-tls-ca apply to --predictor-server\n";
    return 2;
  }
  if (app.count("--human-noise") > 0) args.human_noise = human_noise;
  if (args.seed > std::numeric_limits<std::uint64_t>::max() - static_cast<std::uint64_t>(args.seeds - 1)) {
    std::cerr << "atom-bench: --seed " << args.seed << " with --seeds " << args.seeds
              << ": the last seed would exceed 2^64 - 1\n";
    return 2;
  }
  if (args.out.empty()) {
    std::cerr << "atom-bench: --out: empty; give an output folder\n";
    return 2;
  }
  if (args.dataset.empty()) {  // a flag that would do nothing is an error, not silence
    std::vector<std::string> dataset_only;
    for (const char* flag : {"--goals", "--max-windows", "--prior-vmax", "--prior-distance", "--process-sd-vmax",
                             "--process-sd-distance", "--noise-from-tracks", "--extrapolate-below", "--train-scenes"}) {
      if (app.count(flag) > 0) dataset_only.emplace_back(flag);
    }
    if (!dataset_only.empty()) {
      std::cerr << "atom-bench: " << absl::StrJoin(dataset_only, ", ")
                << (dataset_only.size() == 1 ? " applies" : " apply") << " to --dataset, not to the closed loop\n";
      return 2;
    }
  }
  if (!args.dataset.empty()) {
    if (!args.server.empty() || !args.predictor_server.empty() || !args.render.empty() || args.human_noise) {
      std::cerr << "atom-bench: --server, --predictor-server, --render and --human-noise apply to the closed loop, "
                   "not to --dataset\n";
      return 2;
    }
    const bool predictors_given = app.count("--predictors") > 0;
    args.prior.local_game_neighbours = std::max(args.local_games, 0);
    if (app.count("--process-sd-vmax") > 0) args.prior.process_sd_vmax = args.process_sd_vmax;
    if (app.count("--process-sd-distance") > 0) args.prior.process_sd_distance = args.process_sd_distance;
    if (app.count("--noise-from-tracks") > 0) args.prior.noise_from_tracks = args.noise_from_tracks;
    return atom::bench::CheckStdout(atom::bench::RunDatasetMode(
        args.dataset, predictors_given ? args.predictors : "cv,sf,atom", args.goals, args.max_windows, args.jobs,
        args.prior, args.train_scenes, args.out, args.command));
  }
  return atom::bench::CheckStdout(atom::bench::RunClosedLoop(args));
}

int main(int argc, char** argv) {
  try {
    return Main(argc, argv);
  } catch (const std::exception& e) {  // a last resort: the known error paths return a status
    std::cerr << "atom-bench: unexpected error: " << e.what() << "\n";
    return 1;
  }
}
