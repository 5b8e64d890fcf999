// The study's time-left estimate (studies/time_left.hpp) on made-up progress.
#include <catch2/catch.hpp>

#include "studies/time_left.hpp"

using namespace bagnold::studies;

TEST_CASE("time left: the bare cost model before anything has run far enough", "[study]") {
  // Two workers, 100 units pending, nothing finished, both cases short of calibrating_fraction:
  // the model's own seconds.
  const std::vector<CaseInProgress> running{{50.0, 0.01, 0.0, 3.0}, {10.0, 0.19, 0.0, 3.0}};
  CHECK(seconds_per_cost(0.0, 0.0, running) == 1.0);
  CHECK(seconds_left(100.0, 0.0, 0.0, running, 2) == Approx((100.0 - 0.5 - 1.9) / 2).epsilon(1e-12));
}

TEST_CASE("time left: calibrated by running cases before any case finishes", "[study]") {
  // A case of cost 40 is a quarter done after 20 s: 2 s per unit of cost, where the model said 1.
  const std::vector<CaseInProgress> running{{40.0, 0.25, 0.0, 20.0}};
  CHECK(seconds_per_cost(0.0, 0.0, running) == Approx(2.0).epsilon(1e-12));
  // 100 pending, 10 of them done by the running case: 90 units at 2 s, on one worker.
  CHECK(seconds_left(100.0, 0.0, 0.0, running, 1) == Approx(180.0).epsilon(1e-12));
}

TEST_CASE("time left: finished and running cases calibrate together", "[study]") {
  // Finished: 30 units in 90 s; running: 10 units done in 30 s and 10 in 30 s: 3 s per unit.
  const std::vector<CaseInProgress> running{{20.0, 0.5, 0.0, 30.0}, {50.0, 0.2, 0.0, 30.0}};
  CHECK(seconds_per_cost(30.0, 90.0, running) == Approx(3.0).epsilon(1e-12));
  // Unfinished 170: 170 - 20 = 150 units at 3 s over 2 workers.
  CHECK(seconds_left(170.0, 30.0, 90.0, running, 2) == Approx(150.0 * 3.0 / 2).epsilon(1e-12));
}

TEST_CASE("time left: a running case calibrates by the part timed", "[study]") {
  // 50 % done at its first report (set-up, or a run continued from a checkpoint); 75 % 20 s later:
  // 25 % of cost 40 = 10 units in 20 s.
  const std::vector<CaseInProgress> running{{40.0, 0.75, 0.5, 20.0}};
  CHECK(seconds_per_cost(0.0, 0.0, running) == Approx(2.0).epsilon(1e-12));
  // What is left counts all that is done: 40 - 30 = 10 units at 2 s.
  CHECK(seconds_left(40.0, 0.0, 0.0, running, 1) == Approx(20.0).epsilon(1e-12));
  // A timed part below the calibrating fraction does not calibrate.
  const std::vector<CaseInProgress> barely{{40.0, 0.75, 0.6, 8.0}};
  CHECK(seconds_per_cost(0.0, 0.0, barely) == 1.0);
}

TEST_CASE("time left is never negative", "[study]") {
  const std::vector<CaseInProgress> running{{40.0, 1.0, 0.0, 10.0}};
  CHECK(seconds_left(30.0, 0.0, 0.0, running, 1) == 0.0);
}
