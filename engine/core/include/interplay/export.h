/* INTERPLAY_API marks what libinterplay.so exports. Everything else in it is hidden: the code is
 * compiled with hidden visibility and the library is linked with a version script
 * (engine/api/libinterplay.map), so that only the installed headers' API is visible to the
 * programs that load it. C and C++. */
#ifndef INTERPLAY_EXPORT_H
#define INTERPLAY_EXPORT_H

#if defined(__GNUC__) || defined(__clang__)
#define INTERPLAY_API __attribute__((visibility("default")))
#else
#define INTERPLAY_API
#endif

#endif /* INTERPLAY_EXPORT_H */
