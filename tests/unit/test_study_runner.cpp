// Placeholder until the study runner lands.
#include <catch2/catch.hpp>
TEST_CASE("placeholder of study_runner", "[.]") {}
