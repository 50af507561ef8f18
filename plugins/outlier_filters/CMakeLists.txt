skyfix_plugin(outlier_filters SOURCES filters.cc LIBS skyfix::estimators)
