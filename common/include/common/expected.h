// Expected<T, E>: a value or the error that prevented it, shaped after C++23's std::expected (this
// project builds as C++20). The one value-or-error template of the project: the daemon's Result
// (common/result.h), the protocol decoder's DecodeResult (protocol/errors.h) and the client
// library's Expected (envmapd/client_error.h) are this template with their own error types.
//
// Both constructors are implicit, so a function returns a value or an error alike; they construct by
// index, so T and E may even be the same type. Reading the wrong alternative is a contract violation
// and asserts.
#pragma once

#include <cassert>
#include <utility>
#include <variant>

namespace envmap {

template <class T, class E>
class [[nodiscard]] Expected {
 public:
  Expected(T value) : state_(std::in_place_index<0>, std::move(value)) {}  // NOLINT(google-explicit-constructor)
  Expected(E error) : state_(std::in_place_index<1>, std::move(error)) {}  // NOLINT(google-explicit-constructor)

  bool ok() const { return state_.index() == 0; }
  explicit operator bool() const { return ok(); }

  T& value() & {
    assert(ok());
    return std::get<0>(state_);
  }
  const T& value() const& {
    assert(ok());
    return std::get<0>(state_);
  }
  T&& value() && {
    assert(ok());
    return std::get<0>(std::move(state_));
  }
  T* operator->() { return &value(); }
  const T* operator->() const { return &value(); }
  T& operator*() & { return value(); }
  const T& operator*() const& { return value(); }

  const E& error() const {
    assert(!ok());
    return std::get<1>(state_);
  }

 private:
  std::variant<T, E> state_;
};

}  // namespace envmap
