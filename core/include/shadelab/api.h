// What a shadelab library exports. Every library is built with hidden symbols
// (-fvisibility=hidden, CMakeLists.txt), so that a shared build exports its public API and
// nothing of its internals; each public header brackets its declarations with
// SHADELAB_API_BEGIN and SHADELAB_API_END, which give them default visibility. Headers
// and sources of a library's src/ folder do not, and stay hidden.
#pragma once

#define SHADELAB_API_BEGIN _Pragma("GCC visibility push(default)")
#define SHADELAB_API_END _Pragma("GCC visibility pop")
