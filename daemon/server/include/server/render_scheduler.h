// The order in which render requests reach the one GL context: one pending render per client, served
// round-robin across clients.
//
//  * Stale-drop: a client's newer render replaces its pending one; submit() hands back the replaced
//    job so the caller can answer it (the protocol's "superseded" error). The client keeps its place
//    in the rotation, so sending poses faster than they render never moves it ahead of others.
//  * Fairness: clients are served in the order their pending renders arrived; a served client that
//    submits again goes to the back.
//  * Backpressure: pop_next() skips clients the caller says are not ready (their output queue is
//    still full of earlier frames); their pending render waits and can still be superseded, so a slow
//    reader gets the newest pose when it catches up rather than a backlog of old ones.
//
// Header-only and templated on the job so that it is tested without GL or sockets.
#pragma once

#include <cstdint>
#include <deque>
#include <optional>
#include <unordered_map>
#include <utility>

namespace envmap::server {

using ClientId = uint64_t;

template <class Job>
class RenderScheduler {
 public:
  // Queues `job` for `client`; returns the job it superseded, if there was one.
  std::optional<Job> submit(ClientId client, Job job) {
    auto it = pending_.find(client);
    if (it != pending_.end()) {
      std::optional<Job> old(std::move(it->second));
      it->second = std::move(job);
      ++superseded_;
      return old;
    }
    pending_.emplace(client, std::move(job));
    order_.push_back(client);
    return std::nullopt;
  }

  // The next job of the first ready client in rotation order, removed from the scheduler.
  template <class Ready>
  std::optional<std::pair<ClientId, Job>> pop_next(Ready&& ready) {
    for (auto it = order_.begin(); it != order_.end(); ++it) {
      const ClientId client = *it;
      if (!ready(client)) continue;
      order_.erase(it);
      auto p = pending_.find(client);
      if (p == pending_.end()) return std::nullopt;  // cannot happen: order_ and pending_ move together
      std::optional<std::pair<ClientId, Job>> out(std::in_place, client, std::move(p->second));
      pending_.erase(p);
      return out;
    }
    return std::nullopt;
  }
  std::optional<std::pair<ClientId, Job>> pop_next() {
    return pop_next([](ClientId) { return true; });
  }

  // Drops the client's pending job (it disconnected); returns it so the caller can account for it.
  std::optional<Job> cancel(ClientId client) {
    auto it = pending_.find(client);
    if (it == pending_.end()) return std::nullopt;
    std::optional<Job> old(std::move(it->second));
    pending_.erase(it);
    for (auto o = order_.begin(); o != order_.end(); ++o)
      if (*o == client) {
        order_.erase(o);
        break;
      }
    return old;
  }

  // Every pending job, in rotation order (shutdown answers them all).
  template <class Visit>
  void drain(Visit&& visit) {
    while (auto next = pop_next()) visit(next->first, std::move(next->second));
  }

  bool has_pending(ClientId client) const { return pending_.count(client) != 0; }
  // The client's pending job, or null: what a readiness check needs to look at.
  const Job* peek(ClientId client) const {
    auto it = pending_.find(client);
    return it == pending_.end() ? nullptr : &it->second;
  }
  size_t pending() const { return pending_.size(); }
  bool empty() const { return pending_.empty(); }
  uint64_t superseded_total() const { return superseded_; }

 private:
  std::unordered_map<ClientId, Job> pending_;
  std::deque<ClientId> order_;
  uint64_t superseded_ = 0;
};

}  // namespace envmap::server
