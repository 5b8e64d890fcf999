#include <catch2/catch.hpp>

#include "common/observables/contacts.hpp"

using namespace bagnold;

TEST_CASE("coordination number and multi-contact fraction of a small cluster", "[contacts]") {
  ContactCounter counter(5);
  // A chain 0-1-2 and an isolated pair 3-4: Z = 2 * 3 / 5, only particle 1 touches two others.
  counter.add_contact(0, 1);
  counter.add_contact(1, 2);
  counter.add_contact(3, 4);
  const auto s = counter.finish();
  CHECK(s.contacts == 3);
  CHECK(s.coordination == Approx(6.0 / 5.0));
  CHECK(s.multi_contact_fraction == Approx(1.0 / 5.0));
  const auto empty = counter.finish();
  CHECK(empty.contacts == 0);
  CHECK(empty.coordination == 0.0);
}
