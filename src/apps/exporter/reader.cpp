#include "reader.hpp"

#include <vector>

namespace akfilc::apps::exporter {

namespace {

constexpr int kBatch = 64;

/// Takes every sample of `reader`, `f(sample)` for the valid ones.
template <typename T, typename F>
void take(dds_entity_t reader, F f) {
  void* samples[kBatch] = {};
  dds_sample_info_t infos[kBatch];
  for (;;) {
    const dds_return_t n = dds_take(reader, samples, infos, kBatch, kBatch);
    if (n <= 0) return;
    for (int i = 0; i < n; ++i) {
      if (infos[i].valid_data) f(*static_cast<const T*>(samples[i]));
    }
    dds_return_loan(reader, samples, n);
    if (n < kBatch) return;
  }
}

}  // namespace

FleetReader::FleetReader(dds_entity_t participant, Fleet& fleet)
    : participant_(participant), fleet_(fleet) {
  // The states are read, not taken, and kept one per machine: a machine is up while its
  // instance is alive, and Cyclone may drop an instance that the reader has emptied when its
  // writer goes (auto-dispose, then nothing left to show), so that no sample would say it went.
  r_state_ = make_reader(dds::TopicKind::state, 1);
  r_status_ = make_reader(dds::TopicKind::trial_status, 64);
  r_loop_ = make_reader(dds::TopicKind::loop_stats, 64);
  waitset_ = dds::check(dds_create_waitset(participant_), "waitset");
  guard_ = dds::check(dds_create_guardcondition(participant_), "guard condition");
  dds::check(dds_waitset_attach(waitset_, guard_, guard_), "attach");
  const std::pair<dds_entity_t, std::uint32_t> conditions[] = {
      {r_state_, DDS_NOT_READ_SAMPLE_STATE | DDS_ANY_VIEW_STATE | DDS_ANY_INSTANCE_STATE},
      {r_status_, DDS_ANY_STATE},
      {r_loop_, DDS_ANY_STATE}};
  for (const auto& [r, mask] : conditions) {
    const dds_entity_t rc = dds::check(dds_create_readcondition(r, mask), "condition");
    dds::check(dds_waitset_attach(waitset_, rc, rc), "attach");
  }
}

dds_entity_t FleetReader::make_reader(dds::TopicKind t, std::int32_t depth) {
  const dds_entity_t topic = dds::create_topic(participant_, t);
  dds_qos_t* q = dds::topic_qos(t);
  // Statuses and statistics: deeper than the writers' keep-last 1, as akf-ilc-monitor's, so
  // that every trial's status is counted even if this process is descheduled while two trials
  // of one machine end.
  dds_qset_history(q, DDS_HISTORY_KEEP_LAST, depth);
  const dds_entity_t r = dds_create_reader(participant_, topic, q, nullptr);
  dds_delete_qos(q);
  return dds::check(r, dds::topic_name(t));
}

void FleetReader::interrupt() {
  stop_.store(true);
  dds_set_guardcondition(guard_, true);
}

void FleetReader::run() {
  while (!stop_.load()) {
    dds_attach_t triggered[4];
    // At least once a second: the states' instance states are looked at again then.
    dds_waitset_wait(waitset_, triggered, 4, DDS_SECS(1));
    read_states();
    take<akfilc_dds_TrialStatus>(r_status_, [&](const auto& s) { fleet_.on_status(s); });
    take<akfilc_dds_LoopStats>(r_loop_, [&](const auto& s) { fleet_.on_loop(s); });
  }
}

void FleetReader::read_states() {
  // Every machine's last state (one sample each), new or not: its instance state says whether
  // the daemon is still there.
  std::vector<void*> samples(states_cap_, nullptr);
  std::vector<dds_sample_info_t> infos(states_cap_);
  const dds_return_t n = dds_read(r_state_, samples.data(), infos.data(), states_cap_, states_cap_);
  if (n <= 0) return;
  for (int i = 0; i < n; ++i) {
    const auto& s = *static_cast<const akfilc_dds_ControllerState*>(samples[i]);
    if (!infos[i].valid_data) continue;
    if (infos[i].sample_state == DDS_SST_NOT_READ) fleet_.on_state(s);
    if (infos[i].instance_state != DDS_IST_ALIVE) fleet_.on_state_gone(s.machine_id);
  }
  dds_return_loan(r_state_, samples.data(), n);
  // A floor larger than the buffer: twice as large next time.
  if (n == static_cast<dds_return_t>(states_cap_)) states_cap_ *= 2;
}

}  // namespace akfilc::apps::exporter
