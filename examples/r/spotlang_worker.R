# spotlang_worker.R: turn an R function into a spotlang worker (base R and jsonlite only).
#
#   source("spotlang_worker.R")
#   source("train.R")                       # defines train(cp, minsplit, ..., seed)
#   serve(function(params, seed) do.call(train, c(params, seed = seed)))
#
# or, without a glue file, from the spec:
#
#   command = ["Rscript", "spotlang_worker.R", "train.R:objective"]
#
# which sources train.R (from the worker's working directory, the spec's folder) and serves
# its function objective(params, seed).
#
# `params` is a named list of the spec's tuned, fixed and relative variables in the natural
# scale: integers arrive as R integers, numbers as doubles, factor levels as strings. The
# function returns a single number (smaller is better), or list(y = <number>, info = <list>);
# `info` is kept in spotlang's journal (converted with jsonlite::toJSON; NA, NaN and Inf become
# null).
#
# What serve() guarantees:
# - stdout is kept for the protocol: while it runs, everything R prints (print, cat, message,
#   str, an auto-printed value) goes to stderr, i.e. to the run's logs/ folder.
# - set.seed(seed) before each evaluation, with R's default generators (so a function that
#   changed RNGkind() cannot change the next evaluation).
# - an error, and by default a warning too, becomes an error reply with its message (the calls
#   that led to it go to stderr); so does a value that is not a single finite number. The
#   worker carries on with the next request.
# - it exits when spotlang is gone, even in the middle of an evaluation: a small shell loop
#   watches spotlang's pid (SPOTLANG_PID) and kills this R process within a second or two.
#
# Not covered: output written straight to file descriptor 1 by C code or by programs started
# with system() bypasses R's sink and reaches the protocol (spotlang then records "garbage on
# stdout" and restarts the worker); send such output to stderr (system("cmd 1>&2")).
#
# The same file serves both modes: in per-eval mode spotlang closes stdin after one request
# and the loop ends after answering it. The protocol itself: docs/protocol.md of spotlang.

serve <- function(f, warnings = c("error", "log"), input = file("stdin")) {
  warnings <- match.arg(warnings)
  f <- match.fun(f)
  if (!requireNamespace("jsonlite", quietly = TRUE)) {
    stop("spotlang_worker.R needs the jsonlite package (Debian: r-cran-jsonlite)")
  }
  # The watcher starts first, before this process opens any descriptor it could inherit.
  .spotlang_watch_parent()
  proto <- file("/dev/stdout", open = "a", raw = TRUE)
  sink(stderr())
  level <- sink.number()
  on.exit({
    while (sink.number() > 0L) sink()
    close(proto)
  }, add = TRUE)
  if (!isOpen(input)) open(input, "r")
  repeat {
    line <- readLines(input, n = 1L, warn = FALSE)
    if (length(line) == 0L) break
    if (!nzchar(trimws(line))) next
    req <- .spotlang_request(line)
    reply <- .spotlang_reply(req$id, .spotlang_answer(f, req, warnings))
    # User code may have left sinks open or removed ours: restore the one diversion.
    while (sink.number() > level) sink()
    while (sink.number() < level) sink(stderr())
    writeLines(reply, proto, useBytes = TRUE)
    flush(proto)
  }
  invisible(NULL)
}

.spotlang_request <- function(line) {
  req <- tryCatch(jsonlite::fromJSON(line, simplifyVector = FALSE), error = function(e) e)
  ok <- is.list(req) && !inherits(req, "error") &&
    all(c("id", "params", "seed") %in% names(req)) &&
    is.numeric(req$id) && length(req$id) == 1L &&
    is.numeric(req$seed) && length(req$seed) == 1L && is.list(req$params)
  if (!ok) {
    why <- if (inherits(req, "error")) conditionMessage(req) else "not a request"
    message("spotlang_worker: unreadable request ", substr(line, 1L, 200L), ": ", why)
    quit(save = "no", status = 2L)
  }
  if (length(req$params) == 0L) req$params <- structure(list(), names = character(0))
  req
}

# Seeds beyond R's integer range are taken modulo 2^31 - 1.
.spotlang_seed <- function(seed) {
  set.seed(as.integer(seed %% .Machine$integer.max),
           kind = "default", normal.kind = "default", sample.kind = "default")
}

# The frame that calls the user's function, so that error traces can start below it.
.spotlang_call <- function(f, params, seed) f(params, seed)

.spotlang_trace <- function(what, cond) {
  calls <- sys.calls()
  mine <- which(vapply(calls, function(cl) identical(cl[[1L]], quote(.spotlang_call)),
                       logical(1)))
  if (length(mine) > 0L) calls <- calls[-seq_len(max(mine))]
  # Stop at R's own condition plumbing (stop(), warning(), the handlers below them).
  plumbing <- vapply(calls, function(cl) {
    is.symbol(cl[[1L]]) && as.character(cl[[1L]]) %in%
      c("stop", "warning", ".handleSimpleError", ".signalSimpleWarning", "signalCondition")
  }, logical(1))
  if (any(plumbing)) calls <- calls[seq_len(which(plumbing)[1L] - 1L)]
  message(what, ": ", conditionMessage(cond))
  for (cl in utils::tail(calls, 20L)) {
    message("  at ", substr(paste(deparse(cl, nlines = 1L), collapse = ""), 1L, 200L))
  }
}

.spotlang_answer <- function(f, req, warnings) {
  seed <- req$seed
  result <- tryCatch(
    withCallingHandlers(
      {
        .spotlang_seed(seed)
        list(value = .spotlang_call(f, req$params, seed))
      },
      error = function(e) .spotlang_trace("Error", e),
      warning = function(w) {
        .spotlang_trace("Warning", w)
        if (warnings == "log") invokeRestart("muffleWarning")
      }
    ),
    error = function(e) list(error = paste0("Error: ", conditionMessage(e))),
    warning = function(w) list(error = paste0("Warning: ", conditionMessage(w)))
  )
  if (!is.null(result$error)) return(result)
  .spotlang_value(result$value)
}

# list(y, info) or list(error) from whatever the function returned.
.spotlang_value <- function(value) {
  info <- NULL
  if (is.list(value)) {
    if (!("y" %in% names(value))) {
      return(list(error = "the objective returned a list without `y`"))
    }
    info <- value$info
    value <- value$y
  }
  if (!is.numeric(value) || length(value) != 1L) {
    what <- if (is.null(value)) "NULL" else sprintf("%s of length %d", class(value)[1L],
                                                    length(value))
    return(list(error = sprintf("the objective returned %s; a single number was expected",
                                what)))
  }
  y <- as.numeric(value)
  if (!is.finite(y)) return(list(error = paste("the objective returned", format(y))))
  list(y = y, info = info)
}

# The shortest decimal that reads back as the same double (jsonlite keeps 15 digits only).
.spotlang_number <- function(y) {
  for (digits in 15:17) {
    s <- sprintf("%.*g", digits, y)
    if (as.numeric(s) == y) break
  }
  s
}

.spotlang_json <- function(x) {
  as.character(jsonlite::toJSON(x, auto_unbox = TRUE, digits = NA, na = "null",
                                null = "null", force = TRUE))
}

.spotlang_reply <- function(id, out) {
  head <- paste0('{"id":', sprintf("%.0f", as.numeric(id)))
  if (!is.null(out$error)) {
    return(paste0(head, ',"error":', .spotlang_json(enc2utf8(out$error)), "}"))
  }
  reply <- paste0(head, ',"y":', .spotlang_number(out$y))
  if (!is.null(out$info)) {
    info <- tryCatch(.spotlang_json(out$info), error = function(e) {
      .spotlang_json(paste(utils::capture.output(print(out$info)), collapse = "\n"))
    })
    reply <- paste0(reply, ',"info":', info)
  }
  paste0(reply, "}")
}

# Workers run in their own process group, so Ctrl-C in spotlang's terminal does not reach
# them; without this, a long evaluation would run on after spotlang is gone. A shell loop
# (stdin, stdout and stderr on /dev/null, so it holds none of the protocol's pipes) polls
# spotlang's pid and this process's, and kills this process once spotlang has gone.
.spotlang_watch_parent <- function() {
  watched <- suppressWarnings(as.integer(Sys.getenv("SPOTLANG_PID", "")))
  if (is.na(watched) || watched <= 1L) return(invisible(FALSE))
  me <- Sys.getpid()
  loop <- sprintf(
    "while kill -0 %d 2>/dev/null && kill -0 %d 2>/dev/null; do sleep 1; done; kill -KILL %d 2>/dev/null",
    watched, me, me
  )
  system(paste("sh -c", shQuote(loop), "</dev/null >/dev/null 2>&1"), wait = FALSE)
  invisible(TRUE)
}

# Run as a script: Rscript spotlang_worker.R FILE.R:FUNCTION
local({
  script <- sub("^--file=", "", grep("^--file=", commandArgs(FALSE), value = TRUE))
  if (length(script) == 1L && basename(script) == "spotlang_worker.R") {
    args <- commandArgs(TRUE)
    if (length(args) != 1L || !grepl(":", args, fixed = TRUE)) {
      message("usage: Rscript spotlang_worker.R FILE.R:FUNCTION")
      quit(save = "no", status = 2L)
    }
    file <- sub(":[^:]*$", "", args)
    name <- sub("^.*:", "", args)
    source(file, local = globalenv())
    serve(get(name, envir = globalenv(), mode = "function"))
    quit(save = "no", status = 0L)
  }
})
