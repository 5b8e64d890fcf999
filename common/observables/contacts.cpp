#include "common/observables/contacts.hpp"

#include <algorithm>

namespace bagnold {

ContactSample ContactCounter::finish() {
  ContactSample s;
  const std::size_t n = per_particle_.size();
  s.contacts = contacts_;
  if (n > 0) {
    s.coordination = 2.0 * static_cast<double>(contacts_) / static_cast<double>(n);
    const auto multi = std::count_if(per_particle_.begin(), per_particle_.end(), [](unsigned c) { return c >= 2; });
    s.multi_contact_fraction = static_cast<double>(multi) / static_cast<double>(n);
  }
  std::fill(per_particle_.begin(), per_particle_.end(), 0u);
  contacts_ = 0;
  return s;
}

} // namespace bagnold
