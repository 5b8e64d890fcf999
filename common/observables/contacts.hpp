#pragma once
// Contact statistics of one configuration: mean coordination number Z = 2 n_contacts / N and the
// fraction of particles touching two or more others at once (multi-particle contact, the signature of
// force chains; Campbell 2002). Feed every touching pair once per sample.
#include <cstddef>
#include <vector>

namespace bagnold {

struct ContactSample {
  double coordination = 0.0;
  double multi_contact_fraction = 0.0;
  std::size_t contacts = 0;
};

class ContactCounter {
public:
  explicit ContactCounter(std::size_t particles) : per_particle_(particles, 0) {}
  void add_contact(std::size_t i, std::size_t j) {
    ++per_particle_[i];
    ++per_particle_[j];
    ++contacts_;
  }
  // Statistics of the pairs fed since the last finish(); then resets.
  ContactSample finish();

private:
  std::vector<unsigned> per_particle_;
  std::size_t contacts_ = 0;
};

} // namespace bagnold
