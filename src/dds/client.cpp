#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <random>
#include <unistd.h>

#include <akfilc/dds/client.hpp>
#include <akfilc/dds/domain.hpp>

namespace akfilc::dds {

namespace {

double steady_s() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

bool same_guid(const dds_guid_t& a, const dds_guid_t& b) {
  return std::memcmp(a.v, b.v, sizeof a.v) == 0;
}

/// The participant of a remote endpoint matched by `entity`, or nullopt if it went meanwhile.
template <typename Get>
std::optional<dds_guid_t> participant_of(Get get, dds_entity_t entity, dds_instance_handle_t ih) {
  dds_builtintopic_endpoint_t* ep = get(entity, ih);
  if (ep == nullptr) return std::nullopt;
  const dds_guid_t g = ep->participant_key;
  dds_builtintopic_free_endpoint(ep);
  return g;
}

/// Whether `entity` (a writer or a reader) has matched an endpoint of `target`'s participant
/// (any endpoint when target is null).
template <typename List, typename Get>
bool matched(List list, Get get, dds_entity_t entity, const DaemonInfo* target) {
  dds_instance_handle_t handles[64];
  const dds_return_t n = list(entity, handles, 64);
  if (n <= 0) return false;
  if (target == nullptr) return true;
  const auto m = static_cast<std::size_t>(std::min<dds_return_t>(n, 64));
  for (std::size_t i = 0; i < m; ++i) {
    const auto p = participant_of(get, entity, handles[i]);
    if (p && same_guid(*p, target->participant)) return true;
  }
  return false;
}

}  // namespace

std::string make_request_id() {
  char host[65] = {};
  if (gethostname(host, sizeof host - 1) != 0) std::strcpy(host, "host");
  // The daemon accepts printable ASCII only; a host name is, but be sure.
  for (char* c = host; *c != '\0'; ++c) {
    if (*c < 0x21 || *c > 0x7e) *c = '_';
  }
  timespec ts{};
  clock_gettime(CLOCK_REALTIME, &ts);
  const long long ns = static_cast<long long>(ts.tv_sec) * 1000000000LL + ts.tv_nsec;
  std::random_device rd;
  const unsigned r = rd();
  char buf[128];
  std::snprintf(buf, sizeof buf, "%s-%ld-%lld-%08x", host, static_cast<long>(getpid()), ns, r);
  return buf;
}

CommandClient::CommandClient(dds_entity_t participant) : participant_(participant) {
  writer_ = create_writer(participant_, TopicKind::command);
  replies_ = create_reader(participant_, TopicKind::command_reply);
  states_ = create_reader(participant_, TopicKind::state);
  check(dds_set_status_mask(writer_, DDS_PUBLICATION_MATCHED_STATUS), "status mask");
  check(dds_set_status_mask(replies_, DDS_SUBSCRIPTION_MATCHED_STATUS), "status mask");
  waitset_ = check(dds_create_waitset(participant_), "waitset");
  replies_ready_ = check(dds_create_readcondition(replies_, DDS_ANY_STATE), "read condition");
  states_ready_ = check(dds_create_readcondition(states_, DDS_ANY_STATE), "read condition");
  check(dds_waitset_attach(waitset_, writer_, writer_), "attach");
  check(dds_waitset_attach(waitset_, replies_, replies_), "attach");
  check(dds_waitset_attach(waitset_, replies_ready_, replies_ready_), "attach");
  check(dds_waitset_attach(waitset_, states_ready_, states_ready_), "attach");
}

CommandClient::~CommandClient() {
  // The participant owns them, but a client may be dropped before its participant.
  dds_delete(waitset_);
  dds_delete(writer_);
  dds_delete(replies_);
  dds_delete(states_);
}

void CommandClient::take_all() {
  // Reading the matched statuses resets them, so that the waitset does not trigger again.
  dds_publication_matched_status_t pm{};
  dds_get_publication_matched_status(writer_, &pm);
  dds_subscription_matched_status_t sm{};
  dds_get_subscription_matched_status(replies_, &sm);

  constexpr int kMax = 16;
  void* samples[kMax] = {};
  dds_sample_info_t infos[kMax];
  for (;;) {
    const dds_return_t n = dds_take(states_, samples, infos, kMax, kMax);
    if (n <= 0) break;
    for (int i = 0; i < n; ++i) {
      if (!infos[i].valid_data) {
        // The daemon's writer went (it exited): its last state stays, marked not alive.
        akfilc_dds_ControllerState key{};
        if (dds_instance_get_key(states_, infos[i].instance_handle, &key) == DDS_RETCODE_OK) {
          if (key.machine_id != nullptr) {
            const auto it = daemons_.find(key.machine_id);
            if (it != daemons_.end()) it->second.alive = false;
          }
          akfilc_dds_ControllerState_free(&key, DDS_FREE_CONTENTS);
        }
        continue;
      }
      const auto& s = *static_cast<const akfilc_dds_ControllerState*>(samples[i]);
      if (s.machine_id == nullptr) continue;
      const auto p =
          participant_of(dds_get_matched_publication_data, states_, infos[i].publication_handle);
      if (!p) continue;
      DaemonInfo d;
      d.machine_id = s.machine_id;
      d.participant = *p;
      d.state = s.state;
      d.trial = s.trial;
      if (daemons_.find(d.machine_id) == daemons_.end()) last_new_daemon_s_ = steady_s();
      daemons_[d.machine_id] = d;
    }
    dds_return_loan(states_, samples, n);
    if (n < kMax) break;
  }
  for (;;) {
    const dds_return_t n = dds_take(replies_, samples, infos, kMax, kMax);
    if (n <= 0) break;
    for (int i = 0; i < n; ++i) {
      if (!infos[i].valid_data) continue;
      const auto& r = *static_cast<const akfilc_dds_CommandReply*>(samples[i]);
      if (r.machine_id == nullptr || r.request_id == nullptr) continue;
      got_[{r.machine_id, r.request_id}] = {r.accepted, r.reason != nullptr ? r.reason : "",
                                            r.state};
    }
    dds_return_loan(replies_, samples, n);
    if (n < kMax) break;
  }
}

bool CommandClient::wait(double until_steady_s) {
  const double left = until_steady_s - steady_s();
  if (left <= 0.0) {
    take_all();
    return false;
  }
  dds_attach_t triggered[4];
  dds_waitset_wait(waitset_, triggered, 4, static_cast<dds_duration_t>(left * 1e9));
  take_all();
  return steady_s() < until_steady_s;
}

std::vector<DaemonInfo> CommandClient::discover(double timeout_s, double settle_s) {
  const double deadline = steady_s() + timeout_s;
  take_all();
  while (daemons_.empty() && wait(deadline)) {
  }
  // Another daemon may be discovered a little later: wait until none has appeared for
  // settle_s, but not longer than needed once every matched state writer (one per daemon) has
  // delivered its state and a tenth of that has passed.
  const double first_s = steady_s();
  while (!daemons_.empty() && steady_s() < std::min(deadline, last_new_daemon_s_ + settle_s)) {
    dds_subscription_matched_status_t sm{};
    dds_get_subscription_matched_status(states_, &sm);
    const double early = first_s + settle_s / 10.0;
    if (daemons_.size() >= sm.current_count && steady_s() >= early) break;
    wait(steady_s() < early ? early : std::min(deadline, last_new_daemon_s_ + settle_s));
  }
  std::vector<DaemonInfo> out;
  for (const auto& [id, d] : daemons_) {
    if (d.alive) out.push_back(d);
  }
  return out;
}

std::optional<DaemonInfo> CommandClient::find(const std::string& machine_id, double timeout_s) {
  const double deadline = steady_s() + timeout_s;
  take_all();
  for (;;) {
    const auto it = daemons_.find(machine_id);
    if (it != daemons_.end() && it->second.alive) return it->second;
    if (!wait(deadline)) break;
  }
  const auto it = daemons_.find(machine_id);
  if (it != daemons_.end() && it->second.alive) return it->second;
  return std::nullopt;
}

bool CommandClient::writer_matched(const DaemonInfo* target) {
  return matched(dds_get_matched_subscriptions, dds_get_matched_subscription_data, writer_, target);
}

bool CommandClient::reply_reader_matched(const DaemonInfo* target) {
  return matched(dds_get_matched_publications, dds_get_matched_publication_data, replies_, target);
}

dds_return_t CommandClient::write(const CommandRequest& r) {
  akfilc_dds_Command c{};
  c.machine_id = dup(r.machine_id);
  c.request_id = dup(r.request_id);
  c.sender = dup(r.sender);
  c.kind = r.kind;
  c.trials = r.trials;
  const dds_return_t rc = dds_write(writer_, &c);
  akfilc_dds_Command_free(&c, DDS_FREE_CONTENTS);
  return rc;
}

CommandOutcome CommandClient::send(const CommandRequest& request, const DaemonInfo* target,
                                   double timeout_s) {
  const double t0 = steady_s();
  const double deadline = t0 + timeout_s;
  CommandRequest r = request;
  if (r.request_id.empty()) r.request_id = make_request_id();
  CommandOutcome out;
  out.request_id = r.request_id;

  take_all();
  while (!writer_matched(target)) {
    if (!wait(deadline)) break;
  }
  if (!writer_matched(target)) {
    out.status = CommandOutcome::Status::no_daemon;
    out.reason = "no matching command reader";
    return out;
  }
  // Both sides' endpoints are normally announced together, so the reply reader matches at the
  // same moment. If it does not (a peer that may not publish replies to us), the command is
  // still worth sending after a short wait: the daemon acts on it, and the second write may
  // still get its reply. Most of the time stays for the reply.
  const double reply_match_until =
      std::min(deadline, steady_s() + std::min(1.0, (deadline - steady_s()) / 4.0));
  while (!reply_reader_matched(target)) {
    if (!wait(reply_match_until)) break;
  }
  out.match_s = steady_s() - t0;

  const auto key = std::make_pair(r.machine_id, r.request_id);
  const double first = steady_s();
  const double resend_at = first + (deadline - first) / 2.0;
  check(write(r), "write the command");
  out.writes = 1;
  for (;;) {
    const auto it = got_.find(key);
    if (it != got_.end()) {
      out.status =
          it->second.accepted ? CommandOutcome::Status::accepted : CommandOutcome::Status::rejected;
      out.reason = it->second.reason;
      out.state = it->second.state;
      out.reply_s = steady_s() - first;
      return out;
    }
    const double now = steady_s();
    if (now >= deadline) break;
    if (out.writes == 1 && now >= resend_at) {
      check(write(r), "write the command again");
      out.writes = 2;
    }
    wait(out.writes == 1 ? resend_at : deadline);
  }
  out.status = CommandOutcome::Status::no_reply;
  out.reason = "no reply";
  return out;
}

}  // namespace akfilc::dds
