// Writes the fuzzer's seed corpus: one valid envelope of every body kind, into the folder given.
#include <cstdio>
#include <fstream>
#include <string>

#include "bus/protocol.hpp"

namespace pb = demlab::bus::pb;

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: make_fuzz_corpus DIR\n");
    return 2;
  }
  demlab::bus::Stamper st("dem-solver", "corpus");
  int k = 0;
  auto put = [&](pb::Envelope e) {
    st.stamp(e, 10, 0.5);
    std::ofstream(std::string(argv[1]) + "/seed_" + std::to_string(k++), std::ios::binary) << e.SerializeAsString();
  };
  pb::Envelope e;
  e.mutable_hello()->set_role("load-controller");
  put(e);
  e.Clear();
  e.mutable_command()->mutable_apply_load()->set_load_kpa(5.886);
  e.mutable_command()->mutable_apply_load()->mutable_hold()->set_chunk_steps(250);
  e.mutable_command()->mutable_apply_load()->mutable_hold()->set_min_chunks(3);
  e.mutable_command()->mutable_apply_load()->mutable_hold()->set_max_chunks(60);
  e.mutable_command()->mutable_apply_load()->mutable_hold()->set_tolerance_m(1e-6);
  put(e);
  e.Clear();
  e.mutable_command()->mutable_configure()->set_scenario_text("[run]\nname = \"x\"\n");
  put(e);
  e.Clear();
  auto* f = e.mutable_particles();
  f->set_n(2);
  f->add_material_names("pdms");
  for (int i = 0; i < 2; ++i) {
    f->add_id(i + 1);
    f->add_material(0);
    f->add_radius(1e-3);
    for (int c = 0; c < 3; ++c) f->add_position(0.001 * (i + c));
  }
  f->set_contact_chunks(1);
  f->set_contacts_total(1);
  put(e);
  e.Clear();
  auto* c = e.mutable_contacts();
  c->set_chunk_count(1);
  c->add_i(0);
  c->add_j(1);
  for (int q = 0; q < 3; ++q) {
    c->add_force(0.1);
    c->add_point(0.001);
  }
  c->add_overlap(1e-6);
  c->add_normal_force(0.1);
  put(e);
  e.Clear();
  e.mutable_chains()->set_chains(1);
  e.mutable_chains()->add_chain_offsets(0);
  e.mutable_chains()->add_chain_offsets(3);
  for (int q = 0; q < 3; ++q) e.mutable_chains()->add_chain_ids(q);
  put(e);
  e.Clear();
  e.mutable_progress()->set_phase("holding");
  put(e);
  e.Clear();
  e.mutable_heartbeat()->set_state("alive");
  put(e);
  return 0;
}
