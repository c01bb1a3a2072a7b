# Read a spotlang run folder into R and redraw two of its plots with base graphics: the
# validation boxplot (tuned vs. default, as in the book's Fig. 11.2) and the progress of the
# tuning (every evaluation, and the best value so far).
#
#   Rscript read_run.R runs/rpart       # writes runs/rpart/r-validation.png, r-progress.png

run <- commandArgs(trailingOnly = TRUE)[1]
if (is.na(run)) run <- "runs/rpart"

# One row per evaluation, tuning and validation; failed ones have y = NA and an `error`.
res <- read.csv(file.path(run, "results.csv"), stringsAsFactors = FALSE)
# Every figure of the report (best configuration, validation samples, statistics).
summary <- jsonlite::fromJSON(file.path(run, "summary.json"))

tune <- res[res$phase == "tune", ]
val <- res[res$phase == "validate", ]
tuned <- val$y[val$config == "tuned"]           # the same as summary$validation$tuned
default <- val$y[val$config == "default"]       # ... and summary$validation$default

if (nrow(val) > 0) {                             # a spec without [validation] has none
  png(file.path(run, "r-validation.png"), width = 800, height = 400)
  boxplot(tuned, default, names = c("tuned", "default"), horizontal = TRUE,
          xlab = "objective y (smaller is better)",
          main = sprintf("%s: validation, %d replicates each", summary$experiment,
                         summary$validation$replicates))
  invisible(dev.off())
}

png(file.path(run, "r-progress.png"), width = 800, height = 450)
k <- tune$eval + 1                               # evaluations, every replicate counted
best <- cummin(ifelse(is.na(tune$y), Inf, tune$y))
plot(k, tune$y, pch = ifelse(tune$iteration == 0, 1, 19),
     xlab = "evaluation", ylab = "objective y (smaller is better)",
     main = sprintf("%s: %d evaluations, best mean %.4g", summary$experiment,
                    summary$evaluations, summary$best_mean$mean))
lines(k, best, type = "s", col = "blue", lwd = 2)
abline(v = summary$initial_evaluations + 0.5, lty = 2)  # end of the initial design
points(k[is.na(tune$y)], rep(max(tune$y, na.rm = TRUE), sum(is.na(tune$y))),
       pch = 4, col = "red")                     # failures, drawn at the top
legend("topright", c("initial design", "SPOT's proposals", "best so far", "failed"),
       pch = c(1, 19, NA, 4), lty = c(NA, NA, 1, NA), col = c(1, 1, "blue", "red"))
invisible(dev.off())

# The tuned configuration, and the statistics of the book's Table 11.3.
print(summary$best_mean$x)
if (!is.null(summary$validation$table_11_3)) {
  print(summary$validation$table_11_3[c("mean_diff", "p_value", "cohens_d")])
}
